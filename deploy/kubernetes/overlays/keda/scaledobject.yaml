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
        # Work queued (1) or running (2): jobs run whole (or a campaign being merged) and
        # campaigns' units; two per replica (its workers).
        query: "SELECT (SELECT count(*) FROM jobs WHERE state IN (1, 2) AND units_done = unit_count) + (SELECT count(*) FROM units WHERE state IN (1, 2))"
        targetQueryValue: "2"
