apiVersion: postgresql.cnpg.io/v1
kind: Cluster
metadata:
  name: orbitlab-db
  labels:
    app.kubernetes.io/name: orbitlab
    app.kubernetes.io/component: database
spec:
  instances: 3
  imageName: ghcr.io/cloudnative-pg/postgresql:15
  primaryUpdateStrategy: unsupervised
  postgresql:
    parameters:
      # Replicas x store-pool-size + headroom (README "Running a cluster"): 10 x 6 + 3 reserved
      # for superusers + the operator's and KEDA's few.
      max_connections: "100"
  bootstrap:
    initdb:
      database: orbitlab
      owner: orbitlab
  storage:
    size: 20Gi
  resources:
    requests:
      cpu: "1"
      memory: 1Gi
