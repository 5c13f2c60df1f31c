// deploy/kubernetes rendered as kustomize would (kustomize.mjs) and every object checked
// against its schema: Kubernetes (kubernetes-models), KEDA and CloudNativePG (their
// @kubernetes-models packages). Then what the schemas cannot say: probes, drain time, the
// references between objects, the connection budget. Nothing contacts a cluster.

import assert from "node:assert/strict";
import path from "node:path";
import { test } from "node:test";
import { fileURLToPath } from "node:url";

import { render } from "./kustomize.mjs";

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "../../deploy/kubernetes");
// Secrets the operator makes (deploy/kubernetes/base/kustomization.yaml) or an operator makes
// for us (CloudNativePG's `<cluster>-app`).
const EXTERNAL_SECRETS = new Set(["orbitlab-db-credentials", "orbitlab-tokens", "orbitlab-db-app"]);

const MODULES = {
  v1: "kubernetes-models/v1",
  "apps/v1": "kubernetes-models/apps/v1",
  "policy/v1": "kubernetes-models/policy/v1",
  "keda.sh/v1alpha1": "@kubernetes-models/keda/keda.sh/v1alpha1",
  "postgresql.cnpg.io/v1": "@kubernetes-models/cloudnative-pg/postgresql.cnpg.io/v1",
};

async function validate(doc) {
  const module = MODULES[doc.apiVersion];
  assert.ok(module, `no schema for ${doc.apiVersion}`);
  const Model = (await import(module))[doc.kind];
  assert.ok(Model, `no ${doc.kind} in ${doc.apiVersion}`);
  new Model(doc).validate();  // throws with the JSON path of what is wrong
}

function conf(docs) {
  const map = docs.find((d) => d.kind === "ConfigMap" && d.metadata.name === "orbitlab-config");
  const values = {};
  for (const line of map.data["orbitlab.conf"].split("\n")) {
    const m = line.match(/^\s*([a-z-]+)\s*=\s*"?([^"]*)"?\s*$/);
    if (m) values[m[1]] = m[2];
  }
  return values;
}

function one(docs, kind, name) {
  const found = docs.filter((d) => d.kind === kind && (!name || d.metadata.name === name));
  assert.equal(found.length, 1, `${kind}/${name ?? "*"}: ${found.length} found`);
  return found[0];
}

function checkServer(docs) {
  const deployment = one(docs, "Deployment", "orbitlab");
  const pod = deployment.spec.template;
  const container = pod.spec.containers[0];
  const settings = conf(docs);
  assert.ok(deployment.spec.replicas >= 2);
  assert.equal(container.livenessProbe.httpGet.path, "/healthz");
  assert.equal(container.readinessProbe.httpGet.path, "/readyz");
  assert.ok(container.startupProbe, "a startup probe covers the wait for the database");
  assert.ok(pod.spec.terminationGracePeriodSeconds >= Number(settings["drain-timeout-s"]) + 10,
            "the grace period covers the drain");
  assert.ok(container.resources.requests.cpu && container.resources.limits.memory);
  assert.equal(pod.spec.securityContext.runAsNonRoot, true);
  assert.ok(container.args.includes("--replica-name=$(POD_NAME)"));
  assert.ok(Number(settings["heartbeat-s"]) < Number(settings["lease-s"]));
  assert.match(settings.store, /^postgresql:\/\/[^:@]+@/, "the store URL names a user and no password");
  // --data-dir (the image's entrypoint: /var/lib/orbitlab) is a writable volume.
  const data = container.volumeMounts.find((m) => m.mountPath === "/var/lib/orbitlab");
  assert.ok(data && !data.readOnly);
  assert.ok(pod.spec.volumes.find((v) => v.name === data.name).emptyDir);
  // Every volume's ConfigMap is rendered; every Secret is rendered or made outside.
  for (const volume of pod.spec.volumes) {
    if (volume.configMap) one(docs, "ConfigMap", volume.configMap.name);
    if (volume.secret) {
      assert.ok(EXTERNAL_SECRETS.has(volume.secret.secretName) ||
                docs.some((d) => d.kind === "Secret" && d.metadata.name === volume.secret.secretName),
                `secret ${volume.secret.secretName}`);
    }
  }
  // Services reach the pods' named ports; the disruption budget selects the same pods.
  const labels = pod.metadata.labels;
  const selects = (selector) => Object.entries(selector).every(([k, v]) => labels[k] === v);
  const ports = new Set(container.ports.map((p) => p.name));
  for (const name of ["orbitlab-http", "orbitlab-grpc"]) {
    const service = one(docs, "Service", name);
    assert.ok(selects(service.spec.selector), name);
    for (const port of service.spec.ports) assert.ok(ports.has(port.targetPort), `${name} -> ${port.targetPort}`);
  }
  assert.ok(selects(one(docs, "PodDisruptionBudget", "orbitlab").spec.selector.matchLabels));
  assert.match(container.image, /^registry\.example\.org\/orbitlab:/);
  return { deployment, settings };
}

test("base: every object is valid and the server's deployment is complete", async () => {
  const docs = render(path.join(ROOT, "base"));
  for (const doc of docs) await validate(doc);
  checkServer(docs);
});

test("cloudnative-pg: the store is the operator's cluster, with room for every replica's pool", async () => {
  const docs = render(path.join(ROOT, "overlays/cloudnative-pg"));
  for (const doc of docs) await validate(doc);
  const { deployment, settings } = checkServer(docs);
  const cluster = one(docs, "Cluster", "orbitlab-db");
  assert.ok(cluster.spec.instances >= 2);
  const host = settings.store.match(/@([^:/]+)/)[1];
  assert.equal(host, `${cluster.metadata.name}-rw`);
  assert.equal(deployment.spec.template.spec.volumes.find((v) => v.name === "db-credentials").secret.secretName,
               `${cluster.metadata.name}-app`);
  const user = settings.store.match(/\/\/([^@]+)@/)[1];
  const database = settings.store.match(/\/([^/?]+)(\?|$)/)[1];
  assert.equal(cluster.spec.bootstrap.initdb.owner, user);
  assert.equal(cluster.spec.bootstrap.initdb.database, database);
});

test("keda: replicas follow queued and running jobs, within the database's connections", async () => {
  const docs = render(path.join(ROOT, "overlays/keda"));
  for (const doc of docs) await validate(doc);
  const { deployment, settings } = checkServer(docs);
  const scaled = one(docs, "ScaledObject", "orbitlab");
  assert.equal(scaled.spec.scaleTargetRef.name, deployment.metadata.name);
  assert.ok(scaled.spec.minReplicaCount >= 2);
  const trigger = scaled.spec.triggers[0];
  assert.equal(trigger.type, "postgresql");
  assert.match(trigger.metadata.query, /FROM jobs WHERE state IN \(1, 2\)/);
  assert.match(trigger.metadata.query, /FROM units WHERE state IN \(1, 2\)/);  // a campaign's units count
  assert.equal(trigger.metadata.host, settings.store.match(/@([^:/]+)/)[1]);
  const auth = one(docs, "TriggerAuthentication", trigger.authenticationRef.name);
  assert.ok(EXTERNAL_SECRETS.has(auth.spec.secretTargetRef[0].name));
  // README "Running a cluster": max_connections >= replicas x (pool + the LISTEN connection) +
  // superuser reserve (3) + a few for the operator and KEDA.
  const maxConnections = Number(one(docs, "Cluster", "orbitlab-db").spec.postgresql.parameters.max_connections);
  const pool = Number(settings["store-pool-size"]);
  assert.ok(maxConnections >= scaled.spec.maxReplicaCount * (pool + 1) + 3 + 5,
            `${maxConnections} connections for ${scaled.spec.maxReplicaCount} x ${pool}`);
});
