# Bounds for the namespace the experiment runs in: pods, CPU and memory, so that a runaway
# scale-up (or many experiments) cannot take the cluster. Sized for the manifests here (one
# replay server, one learner, up to 16 actors); raise them with the actor count.
apiVersion: v1
kind: ResourceQuota
metadata:
  name: rmarl-quota
  labels:
    app.kubernetes.io/name: rmarl
spec:
  hard:
    pods: "24"
    requests.cpu: "40"
    requests.memory: 64Gi
    limits.cpu: "48"
    limits.memory: 96Gi
    persistentvolumeclaims: "4"
---
# Defaults for a container that names no resources, so every pod counts against the quota.
apiVersion: v1
kind: LimitRange
metadata:
  name: rmarl-limits
  labels:
    app.kubernetes.io/name: rmarl
spec:
  limits:
    - type: Container
      default:
        cpu: "1"
        memory: 1Gi
      defaultRequest:
        cpu: 500m
        memory: 512Mi
