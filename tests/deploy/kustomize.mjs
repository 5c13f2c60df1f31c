// The part of kustomize that deploy/kubernetes uses, for offline tests: `resources` (files and
// directories with their own kustomization), `patches` (inline JSON 6902 patches with a
// kind/name target) and `images` (newName/newTag). Anything else in a kustomization is refused,
// so a manifest can never rely on a feature these tests do not render.

import fs from "node:fs";
import path from "node:path";
import YAML from "yaml";

const KNOWN = new Set(["apiVersion", "kind", "resources", "patches", "images"]);

function pointer(pathText) {
  return pathText.split("/").slice(1).map((p) => p.replaceAll("~1", "/").replaceAll("~0", "~"));
}

function applyOperation(doc, op) {
  const keys = pointer(op.path);
  const last = keys.pop();
  let parent = doc;
  for (const key of keys) {
    if (parent[key] === undefined) throw new Error(`patch path ${op.path}: no ${key}`);
    parent = parent[key];
  }
  const index = Array.isArray(parent) ? (last === "-" ? parent.length : Number(last)) : last;
  if (op.op === "add") {
    if (Array.isArray(parent)) parent.splice(index, 0, op.value);
    else parent[index] = op.value;
  } else if (op.op === "replace") {
    if (!(index in parent)) throw new Error(`patch path ${op.path}: nothing to replace`);
    parent[index] = op.value;
  } else if (op.op === "remove") {
    if (!(index in parent)) throw new Error(`patch path ${op.path}: nothing to remove`);
    if (Array.isArray(parent)) parent.splice(index, 1);
    else delete parent[index];
  } else if (op.op === "test") {
    if (JSON.stringify(parent[index]) !== JSON.stringify(op.value)) throw new Error(`patch test ${op.path} failed`);
  } else {
    throw new Error(`patch op ${op.op} is not rendered by these tests`);
  }
}

export function render(directory) {
  const kustomization = YAML.parse(fs.readFileSync(path.join(directory, "kustomization.yaml"), "utf8"));
  for (const key of Object.keys(kustomization)) {
    if (!KNOWN.has(key)) throw new Error(`${directory}: kustomization key "${key}" is not rendered by these tests`);
  }
  const docs = [];
  for (const resource of kustomization.resources ?? []) {
    const where = path.join(directory, resource);
    if (fs.statSync(where).isDirectory()) {
      docs.push(...render(where));
    } else {
      for (const doc of YAML.parseAllDocuments(fs.readFileSync(where, "utf8"))) {
        if (doc.errors.length) throw new Error(`${where}: ${doc.errors[0].message}`);
        const value = doc.toJS();
        if (value) docs.push(value);
      }
    }
  }
  for (const patch of kustomization.patches ?? []) {
    const targets = docs.filter((d) => d.kind === patch.target.kind && d.metadata?.name === patch.target.name);
    if (targets.length !== 1) throw new Error(`${directory}: patch target ${patch.target.kind}/${patch.target.name} matches ${targets.length}`);
    for (const op of YAML.parse(patch.patch)) applyOperation(targets[0], op);
  }
  for (const image of kustomization.images ?? []) {
    for (const doc of docs) {
      for (const container of doc.spec?.template?.spec?.containers ?? []) {
        if (container.image === image.name) container.image = `${image.newName ?? image.name}:${image.newTag ?? "latest"}`;
      }
    }
  }
  return docs;
}
