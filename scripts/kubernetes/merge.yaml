# Merges the shards that shards.yaml's Indexed Job wrote into /data/flat-plate/merged on
# the claim: the single run's outputs, to the bit (summary.json's timing fields aside).
# Apply it once that Job is complete (see shards.yaml):
#
#   kubectl wait --for=condition=complete --timeout=24h job/dropcast-shards
#   kubectl apply -f scripts/kubernetes/merge.yaml
#
# The scene and the run's flags come from the shards' books; the merge reads the scene
# again at the absolute path the shards recorded, so it runs the shards' image.
apiVersion: batch/v1
kind: Job
metadata:
  name: dropcast-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: REGISTRY/dropcast:VERSION   # PLACEHOLDER: the image of shards.yaml
          env:
            - name: SHARDS
              value: "4"   # N, as in shards.yaml
          # All N shard folders, every one once: the merge refuses a missing or repeated
          # shard. `$$` is a plain `$` for the shell: Kubernetes would read `$(...)` as one
          # of its own variables.
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec dropcast merge
              $$(seq -f /data/flat-plate/shards/shard-%g 0 $$((SHARDS - 1)))
              --out /data/flat-plate/merged
          resources:
            requests: {cpu: "1", memory: 1Gi}
            limits: {cpu: "1", memory: 1Gi}
          volumeMounts:
            - {name: runs, mountPath: /data}
      volumes:
        - name: runs
          persistentVolumeClaim:
            claimName: dropcast-runs
