apiVersion: v1
kind: ConfigMap
metadata:
  name: orbitlab-config
  labels:
    app.kubernetes.io/name: orbitlab
data:
  # orbitlab-server --config: `key = value`, keys are the long flag names. The image's
  # entrypoint sets --data-dir, --web-root and the listen addresses.
  orbitlab.conf: |
    store = "postgresql://orbitlab@orbitlab-db-rw:5432/orbitlab?sslmode=require"
    workers = 2
    store-pool-size = 6
    queue-capacity = 1024
    lease-s = 30
    heartbeat-s = 10
    drain-timeout-s = 60
    max-attempts = 3
    allowed-hosts = ".svc,.cluster.local"
    max-connections-per-client = 1024
    log-level = "info"
