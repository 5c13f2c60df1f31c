// The body axes of a seed-000 spacecraft in the orbital frame, drawn with three.js: the faint
// orbital axes E1 (along-track), E2 (orbit normal), E3 (local vertical, up), the body axes
// x1, x2, x3 as arrows, and the body itself (cylinder along x1, panels in the x1x3 plane).
// Rendered on demand (when the attitude or the camera changes), not in an animation loop.
import * as THREE from 'three';
import { OrbitControls } from './vendor/OrbitControls.js';

// S0 section 2: A (body -> orbital, a_ij = E_i . e_j) from gamma, delta, beta in radians; the
// same matrix as engine/attitude/gyrostat.cpp orbital_from_body.
export function orbitalFromBody(gamma, delta, beta) {
  const sg = Math.sin(gamma), cg = Math.cos(gamma);
  const sd = Math.sin(delta), cd = Math.cos(delta);
  const sb = Math.sin(beta), cb = Math.cos(beta);
  return [
    [-sd * cb, cd * sg + sd * sb * cg, cd * cg - sd * sb * sg],
    [sb, cb * cg, -cb * sg],
    [-cd * cb, -sd * sg + cd * sb * cg, -sd * cg - cd * sb * sg],
  ];
}

// Orbital components (E1, E2, E3) -> scene (x right, y up, z to the viewer), a proper rotation:
// E1 -> x, E3 -> y, E2 -> -z.
const toScene = (e1, e2, e3) => new THREE.Vector3(e1, e3, -e2);

const BODY_COLOURS = [0xff6b6b, 0x3fb950, 0x4ea1ff];

function label(text, colour) {
  const canvas = document.createElement('canvas');
  canvas.width = 128; canvas.height = 64;
  const ctx = canvas.getContext('2d');
  ctx.font = 'bold 40px sans-serif';
  ctx.fillStyle = colour;
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.fillText(text, 64, 32);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(canvas), depthTest: false }));
  sprite.scale.set(0.8, 0.4, 1);
  return sprite;
}

export class AttitudeView {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x0c1116);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.1, 100);
    this.camera.position.set(5.5, 3.5, 6.5);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enablePan = false;
    this.controls.addEventListener('change', () => this.render());
    this.scene.add(new THREE.AmbientLight(0xffffff, 1.2));
    const sun = new THREE.DirectionalLight(0xffffff, 2.0);
    sun.position.set(4, 6, 5);
    this.scene.add(sun);

    // Orbital frame: dashed grey axes with their names.
    const orbital = [['E1', toScene(1, 0, 0)], ['E2', toScene(0, 1, 0)], ['E3', toScene(0, 0, 1)]];
    for (const [name, dir] of orbital) {
      const geometry = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), dir.clone().multiplyScalar(3.2)]);
      const line = new THREE.Line(geometry, new THREE.LineDashedMaterial({ color: 0x8a99a8, dashSize: 0.15, gapSize: 0.1 }));
      line.computeLineDistances();
      this.scene.add(line);
      const tag = label(name, '#8a99a8');
      tag.position.copy(dir.clone().multiplyScalar(3.5));
      this.scene.add(tag);
    }

    // The body, built in body axes and turned as a whole.
    this.body = new THREE.Group();
    this.body.matrixAutoUpdate = false;
    const hull = new THREE.Mesh(new THREE.CylinderGeometry(0.45, 0.45, 2.2, 24),
      new THREE.MeshStandardMaterial({ color: 0xb8c2cc, metalness: 0.3, roughness: 0.6 }));
    hull.rotation.z = Math.PI / 2;  // three's cylinder is along y; the body's is along x1
    this.body.add(hull);
    const panel = new THREE.Mesh(new THREE.BoxGeometry(1.0, 0.03, 3.6),
      new THREE.MeshStandardMaterial({ color: 0x2f5fa8, metalness: 0.1, roughness: 0.5 }));
    panel.position.x = -0.4;  // x_b < 0: the panels sit aft of the centre of mass
    this.body.add(panel);
    ['x1', 'x2', 'x3'].forEach((name, k) => {
      const dir = new THREE.Vector3(k === 0 ? 1 : 0, k === 1 ? 1 : 0, k === 2 ? 1 : 0);
      this.body.add(new THREE.ArrowHelper(dir, new THREE.Vector3(), 2.4, BODY_COLOURS[k], 0.3, 0.15));
      const tag = label(name, `#${BODY_COLOURS[k].toString(16).padStart(6, '0')}`);
      tag.position.copy(dir.multiplyScalar(2.75));
      this.body.add(tag);
    });
    this.scene.add(this.body);
    this.resize();
    this.setAngles(0, 0, 0);
  }

  resize() {
    const width = this.canvas.clientWidth || 420, height = this.canvas.clientHeight || 320;
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  // Angles in radians; the body's world matrix has the body axes' scene directions as columns.
  setAngles(gamma, delta, beta) {
    const a = orbitalFromBody(gamma, delta, beta);
    const axes = [0, 1, 2].map((j) => toScene(a[0][j], a[1][j], a[2][j]));
    this.body.matrix.makeBasis(axes[0], axes[1], axes[2]);
    this.body.matrixWorldNeedsUpdate = true;
    this.render();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }
}
