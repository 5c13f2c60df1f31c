# orbitlab on Kubernetes: N replicas sharing one PostgreSQL store (README "Running a cluster").
# Expects two Secrets made by the operator (never in this repository):
#   orbitlab-db-credentials  key `password`     the PostgreSQL password of the store's user
#   orbitlab-tokens          key `tokens.json`  access tokens (hashes only; README "Operating orbitlab")
# and a PostgreSQL reachable as in orbitlab.conf's `store` (overlays/cloudnative-pg brings one).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - configmap.yaml
  - deployment.yaml
  - service.yaml
  - poddisruptionbudget.yaml
images:
  - name: orbitlab
    newName: registry.example.org/orbitlab
    newTag: "0.15.0"
