# lsre eval as a Kubernetes Indexed Job, then the merge: pod i evaluates the
# test clips of shard i/4 into /data/eval/shard-i (a tally of counts, the
# traces it would plot); the merge Job, started once this one has completed
# (kubectl wait --for=condition=complete job/lsre-eval), writes the report,
# the same as one run over every clip.
apiVersion: batch/v1
kind: Job
metadata:
  name: lsre-eval
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: lsre
          image: registry.example.com/lsre:1
          command: ["sh", "-c", "exec lsre eval --dataset /data/paper --model /models/lsre-v1.safetensors
                     --shards 4 --threads 2 --out /data/eval/shard-$JOB_COMPLETION_INDEX"]
          resources:
            requests: {cpu: "2", memory: 2Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: models, mountPath: /models, readOnly: true}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: lsre-data}
        - name: models
          persistentVolumeClaim: {claimName: lsre-models}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: lsre-eval-merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: lsre
          image: registry.example.com/lsre:1
          command: ["sh", "-c", "exec lsre eval merge /data/eval/shard-0 /data/eval/shard-1 /data/eval/shard-2
                     /data/eval/shard-3 --out /data/eval/report"]
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: models, mountPath: /models, readOnly: true}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: lsre-data}
        - name: models
          persistentVolumeClaim: {claimName: lsre-models}
