# Who may connect to whom (enforced by a CNI that implements NetworkPolicy). mTLS and tokens
# decide what a caller may do; these decide who can open a connection at all.
# The replay server: actors (Insert, the schema) and the learner (Sample, UpdatePriorities,
# Info) only; monitor and admin pods reach its /metrics port alone.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: rmarl-replay-ingress
  labels:
    app.kubernetes.io/name: rmarl
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: rmarl
      app.kubernetes.io/component: replay
  policyTypes: ["Ingress"]
  ingress:
    - from:
        - podSelector:
            matchLabels:
              app.kubernetes.io/name: rmarl
              app.kubernetes.io/component: actor
        - podSelector:
            matchLabels:
              app.kubernetes.io/name: rmarl
              app.kubernetes.io/component: learner
      ports:
        - protocol: TCP
          port: 50051
    # /metrics: monitor pods (label rmarl.io/role: monitor: Prometheus with the read-only
    # monitor token) and admin pods.
    - from:
        - podSelector:
            matchLabels:
              rmarl.io/role: monitor
        - podSelector:
            matchLabels:
              rmarl.io/role: admin
      ports:
        - protocol: TCP
          port: 50061
---
# The learner: actors (weights, episode reports) and admin pods (label
# rmarl.io/role: admin, for rmarlctl status) only. Its own liveness probe runs inside the pod.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: rmarl-learner-ingress
  labels:
    app.kubernetes.io/name: rmarl
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: rmarl
      app.kubernetes.io/component: learner
  policyTypes: ["Ingress"]
  ingress:
    - from:
        - podSelector:
            matchLabels:
              app.kubernetes.io/name: rmarl
              app.kubernetes.io/component: actor
        - podSelector:
            matchLabels:
              rmarl.io/role: admin
      ports:
        - protocol: TCP
          port: 50052
    # /metrics and the dashboard: monitor and admin pods only.
    - from:
        - podSelector:
            matchLabels:
              rmarl.io/role: monitor
        - podSelector:
            matchLabels:
              rmarl.io/role: admin
      ports:
        - protocol: TCP
          port: 50062
---
# Actors accept no connections.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: rmarl-actor-ingress
  labels:
    app.kubernetes.io/name: rmarl
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: rmarl
      app.kubernetes.io/component: actor
  policyTypes: ["Ingress"]
