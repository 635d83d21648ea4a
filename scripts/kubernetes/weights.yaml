# The weights of the run that shards.yaml splits: one pod runs `dropcast weights` into
# /data/flat-plate/weights on the claim, drawing every droplet of the run once, so that
# each shard draws only its own. Apply it first, and the shards once it is complete:
#
#   kubectl apply -f scripts/kubernetes/weights.yaml
#   kubectl wait --for=condition=complete --timeout=1h job/dropcast-weights
#   kubectl apply -f scripts/kubernetes/shards.yaml
#
# Its scene and flags must be the shards' (`args` in shards.yaml): weights of another run
# are refused by every shard. This file also holds the claim that the weights, the shards
# and the merge share, so it is applied first.
---
# The weights, the shards and the merge write to one volume from pods on any node: ReadWriteMany
# (NFS, CephFS, a cloud file share). Set storageClassName to such a class of your cluster.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: dropcast-runs
spec:
  accessModes: ["ReadWriteMany"]
  # storageClassName: nfs-client   # <- a ReadWriteMany class of your cluster
  resources:
    requests:
      storage: 10Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: dropcast-weights
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: weights
          image: REGISTRY/dropcast:VERSION   # PLACEHOLDER: the image of shards.yaml
          env:
            # Drawing the droplets runs on every CPU of the pod's limit.
            - name: RAYON_NUM_THREADS
              valueFrom:
                resourceFieldRef:
                  resource: limits.cpu
          args:
            - weights
            - /opt/dropcast/scenes/flat-plate-500mm.toml
            - --out
            - /data/flat-plate/weights
            - --droplets
            - "10000000"
          resources:
            requests: {cpu: "2", memory: 1Gi}
            limits: {cpu: "2", memory: 1Gi}
          volumeMounts:
            - {name: runs, mountPath: /data}
      volumes:
        - name: runs
          persistentVolumeClaim:
            claimName: dropcast-runs
