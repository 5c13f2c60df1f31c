# Voluntary disruptions (node drains) leave at least one replica taking jobs.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: orbitlab
  labels:
    app.kubernetes.io/name: orbitlab
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: orbitlab
      app.kubernetes.io/component: server
