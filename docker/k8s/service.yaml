apiVersion: v1
kind: Service
metadata:
  name: shyway
  labels:
    app.kubernetes.io/name: shyway
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: shyway
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
