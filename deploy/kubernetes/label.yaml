# lsre label as a Kubernetes Indexed Job over a dataset on the shared volume:
# pod i labels the clips of shard i/8. With a VLM (--config) every pod asks
# the endpoint; they share the answer cache in the dataset folder (each
# answer written whole, then renamed), so a retried pod asks again only what
# was not answered. Pod 0 writes teacher.json.
apiVersion: batch/v1
kind: Job
metadata:
  name: lsre-label
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: lsre
          image: registry.example.com/lsre:1
          command: ["lsre", "label", "--dataset", "/data/drives", "--config", "/config/vlm.toml", "--shards", "8"]
          env:
            - name: VLM_API_KEY  # the variable named by api_key_env in vlm.toml
              valueFrom: {secretKeyRef: {name: lsre-vlm, key: api-key}}
          resources:
            requests: {cpu: "1", memory: 1Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: config, mountPath: /config, readOnly: true}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: lsre-data}
        - name: config
          configMap: {name: lsre-vlm-config}  # vlm.toml and its prompt
