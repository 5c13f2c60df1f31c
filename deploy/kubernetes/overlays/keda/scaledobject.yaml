apiVersion: keda.sh/v1alpha1
kind: TriggerAuthentication
metadata:
  name: orbitlab-db
  labels:
    app.kubernetes.io/name: orbitlab
spec:
  secretTargetRef:
    - parameter: password
      name: orbitlab-db-app
      key: password
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: orbitlab
  labels:
    app.kubernetes.io/name: orbitlab
spec:
  scaleTargetRef:
    name: orbitlab
  minReplicaCount: 2
  maxReplicaCount: 10
  pollingInterval: 15
  # Scaling down drains a replica (SIGTERM, drain-timeout-s): wait before taking workers away.
  cooldownPeriod: 300
  triggers:
    - type: postgresql
      authenticationRef:
        name: orbitlab-db
      metadata:
        host: orbitlab-db-rw
        port: "5432"
        userName: orbitlab
        dbName: orbitlab
        sslmode: require
        # Queued (1) and running (2) jobs; two per replica (its workers).
        query: "SELECT count(*) FROM jobs WHERE state IN (1, 2)"
        targetQueryValue: "2"
