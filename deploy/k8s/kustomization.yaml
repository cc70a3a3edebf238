# kubectl apply -k deploy/k8s   (see README.md). Add `namespace: NAME` here to deploy into one,
# and an `images:` entry to point rmarl:latest at your registry.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - quota.yaml
  - configmap.yaml
  - replay.yaml
  - learner.yaml
  - actor.yaml
