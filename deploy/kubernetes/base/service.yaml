apiVersion: v1
kind: Service
metadata:
  name: orbitlab-http
  labels:
    app.kubernetes.io/name: orbitlab
spec:
  selector:
    app.kubernetes.io/name: orbitlab
    app.kubernetes.io/component: server
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
      appProtocol: http
---
apiVersion: v1
kind: Service
metadata:
  name: orbitlab-grpc
  labels:
    app.kubernetes.io/name: orbitlab
spec:
  selector:
    app.kubernetes.io/name: orbitlab
    app.kubernetes.io/component: server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
