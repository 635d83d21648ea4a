# A dropcast run as N shards on Kubernetes: an Indexed Job whose pod I runs
# `dropcast run SCENE --shard I/N --weights DIR` (I from 0, the pod's JOB_COMPLETION_INDEX)
# onto the shared PersistentVolumeClaim of weights.yaml, whose Job wrote the run's weights
# there first. merge.yaml combines the shards once this Job has completed:
#
#   kubectl apply -f scripts/kubernetes/weights.yaml
#   kubectl wait --for=condition=complete --timeout=1h job/dropcast-weights
#   kubectl apply -f scripts/kubernetes/shards.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/dropcast-shards
#   kubectl apply -f scripts/kubernetes/merge.yaml
#   kubectl wait --for=condition=complete --timeout=1h job/dropcast-merge
#
# The merge is a Job of its own, applied only after this one is complete: a Job cannot wait
# for another, and a merge started early would find shards missing and fail. (If a shard
# fails for good, this Job turns Failed instead and `kubectl wait` times out: see
# `kubectl describe job/dropcast-shards`.)
#
# To change the run: N is `completions` and SHARDS here and SHARDS in merge.yaml; the scene,
# --droplets and the output folder are in `args`, here and in weights.yaml alike. Every pod
# mounts the claim at /data and runs the same image, so the scene is at the same absolute
# path in each and in the merge, as dropcast requires: a scene of the image
# (/opt/dropcast/scenes) or your own copied onto the claim (/data/scenes/...). Jobs cannot
# be changed once created: for another run, `kubectl delete job dropcast-weights
# dropcast-shards dropcast-merge` first (the outputs on the claim stay, and the next run
# replaces them).
---
apiVersion: batch/v1
kind: Job
metadata:
  name: dropcast-shards
spec:
  completionMode: Indexed
  completions: 4    # N, the number of shards: pods 0 .. N-1
  parallelism: 4    # how many run at once
  backoffLimit: 3   # retries in all; a retried pod keeps its index, so its shard
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          # PLACEHOLDER: build and push the image yourself (scripts/kubernetes/Dockerfile):
          #   docker build -f scripts/kubernetes/Dockerfile -t REGISTRY/dropcast:VERSION .
          #   docker push REGISTRY/dropcast:VERSION
          # The shards and the merge must run the same image: a merge refuses books
          # written by another dropcast version.
          image: REGISTRY/dropcast:VERSION
          env:
            - name: SHARDS
              value: "4"   # N, as completions
            # dropcast flies on one thread per CPU it sees, which in a pod is the node's:
            # give it the pod's CPU limit instead (rounded up to whole CPUs).
            - name: RAYON_NUM_THREADS
              valueFrom:
                resourceFieldRef:
                  resource: limits.cpu
          # Kubernetes expands $(VAR) from the container's environment, where the Job
          # controller puts JOB_COMPLETION_INDEX.
          args:
            - run
            - /opt/dropcast/scenes/flat-plate-500mm.toml
            - --out
            - /data/flat-plate/shards/shard-$(JOB_COMPLETION_INDEX)
            - --shard
            - $(JOB_COMPLETION_INDEX)/$(SHARDS)
            - --weights
            - /data/flat-plate/weights
            - --droplets
            - "10000000"
          # dropcast checks a run's memory against the pod's cgroup limit before it starts.
          resources:
            requests: {cpu: "2", memory: 1Gi}
            limits: {cpu: "2", memory: 1Gi}
          volumeMounts:
            - {name: runs, mountPath: /data}
      volumes:
        - name: runs
          persistentVolumeClaim:
            claimName: dropcast-runs
