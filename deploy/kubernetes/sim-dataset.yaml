# lsre sim dataset as a Kubernetes Indexed Job: pod i of 4 renders the clips
# of shard i/4 into the shared volume (JOB_COMPLETION_INDEX gives i); pod 0
# also writes splits.json. A failed pod is retried alone and rewrites only
# its own clips. See deploy/README.md for the volume and the image.
apiVersion: batch/v1
kind: Job
metadata:
  name: lsre-sim-dataset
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
          image: registry.example.com/lsre:1  # an image with lsre installed
          command: ["lsre", "sim", "dataset", "--preset", "paper", "--out", "/data/paper", "--shards", "4",
                    "--threads", "2"]
          resources:
            requests: {cpu: "2", memory: 2Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: lsre-data}  # ReadWriteMany: every pod writes into it
