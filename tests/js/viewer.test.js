/* Unit tests of the viewer page's JavaScript (meshforge/viewer/viewer.js), run with `node --test`.
 *
 * tests/test_viewer.py runs this file with MESHFORGE_VIEWER_JS pointing at the installed script
 * and MESHFORGE_VIEWER_FIXTURE at values that meshforge.render computed in Python for the same
 * inputs (fitted cameras, projections, colour maps, number labels): the page must agree with
 * the software renderer.  Without the fixture only the analytic checks run.
 */
"use strict";
const test = require("node:test");
const assert = require("node:assert/strict");
const fs = require("node:fs");
const path = require("node:path");

const script = process.env.MESHFORGE_VIEWER_JS
  || path.join(__dirname, "..", "..", "src", "meshforge", "viewer", "viewer.js");
const MF = require(script);
const fixture = process.env.MESHFORGE_VIEWER_FIXTURE
  ? JSON.parse(fs.readFileSync(process.env.MESHFORGE_VIEWER_FIXTURE, "utf8")) : null;

const close = (a, b, tolerance, what) => {
  assert.ok(Math.abs(a - b) <= tolerance * Math.max(1, Math.abs(b)), `${what}: ${a} vs ${b}`);
};
const closeVector = (a, b, tolerance, what) => a.forEach((x, i) => close(x, b[i], tolerance, `${what}[${i}]`));

test("fitted cameras agree with meshforge.render.fit_camera", { skip: !fixture }, () => {
  const points = new Float64Array(fixture.points.flat());
  for (const c of fixture.cameras) {
    const camera = MF.fitCamera([points], [fixture.points.length], c.view, c.up, c.aspect, c.projection, c.fov);
    closeVector(camera.eye, c.eye, 1e-9, `${c.view} ${c.projection} eye`);
    closeVector(camera.target, c.target, 1e-12, `${c.view} target`);
    closeVector(camera.up, c.camera_up, 1e-12, `${c.view} up`);
    if (c.projection === "orthographic") close(camera.height, c.height, 1e-9, `${c.view} height`);
  }
});

test("projected points agree with Camera.project", { skip: !fixture }, () => {
  for (const c of fixture.projections) {
    fixture.points.forEach((p, i) => {
      const [column, row, depth] = MF.projectPoint(c.camera, p, c.width, c.height);
      close(column, c.columns[i], 1e-9, "column");
      close(row, c.rows[i], 1e-9, "row");
      close(depth, c.depths[i], 1e-9, "depth");
    });
  }
});

test("colour-bar labels format as Python's .3g", { skip: !fixture }, () => {
  fixture.numbers.forEach(([value, text]) => assert.equal(MF.formatNumber(value), text, `${value}`));
});

test("orbit keeps the distance to the target and an orthonormal frame", () => {
  let camera = { eye: [0, 0, 5], target: [1, 2, 3], up: [0, 1, 0], fov: 30, projection: "perspective" };
  const distance = MF.norm(MF.sub(camera.eye, camera.target));
  for (let i = 0; i < 20; i++) camera = MF.orbit(camera, 0.3, -0.2);
  close(MF.norm(MF.sub(camera.eye, camera.target)), distance, 1e-9, "distance");
  const f = MF.frame(camera);
  close(MF.dot(f.right, f.up), 0, 1e-9, "right.up");
  close(MF.dot(f.up, f.forward), 0, 1e-9, "up.forward");
  close(MF.norm(f.up), 1, 1e-9, "|up|");
});

test("pan moves eye and target together; zoom scales the distance", () => {
  const camera = { eye: [0, 0, 4], target: [0, 0, 0], up: [0, 1, 0], fov: 60, projection: "perspective" };
  const moved = MF.pan(camera, 100, 0, 400);
  closeVector(MF.sub(moved.eye, moved.target), MF.sub(camera.eye, camera.target), 1e-12, "offset");
  // a quarter of the viewport height to the right moves the scene left by a quarter of the visible height
  close(moved.target[0], -0.25 * 2 * 4 * Math.tan(Math.PI / 6), 1e-12, "pan");
  close(MF.norm(MF.sub(MF.zoom(camera, 0.5).eye, camera.target)), 2, 1e-12, "zoom");
  close(MF.zoom({ ...camera, projection: "orthographic", height: 3 }, 2).height, 6, 1e-12, "ortho zoom");
});

test("view and projection matrices put the eye at the origin and the fov edge at the frame edge", () => {
  const camera = { eye: [1, 2, 9], target: [1, 2, 3], up: [0, 1, 0], fov: 40, projection: "perspective" };
  const m = MF.viewMatrix(camera);
  const apply = (mat, p) => [0, 1, 2, 3].map((r) => mat[r] * p[0] + mat[4 + r] * p[1] + mat[8 + r] * p[2] + mat[12 + r]);
  closeVector(apply(m, camera.eye).slice(0, 3), [0, 0, 0], 1e-6, "eye");
  closeVector(apply(m, camera.target).slice(0, 3), [0, 0, -6], 1e-6, "target");
  const p = MF.projectionMatrix(camera, 1.5, 1, 100);
  const edge = [0, 6 * Math.tan((20 * Math.PI) / 180), -6, 1];
  const clip = [0, 1, 2, 3].map((r) => p[r] * edge[0] + p[4 + r] * edge[1] + p[8 + r] * edge[2] + p[12 + r]);
  close(clip[1] / clip[3], 1, 1e-6, "ndc y");
  const depth = (z) => {  // the near plane maps to -1, the far plane to +1
    const c = [0, 1, 2, 3].map((r) => p[8 + r] * z + p[12 + r]);
    return c[2] / c[3];
  };
  close(depth(-1), -1, 1e-6, "near");
  close(depth(-100), 1, 1e-6, "far");
});

test("base64 and hex tables decode to their bytes", () => {
  assert.deepEqual(Array.from(MF.base64ToBytes("AAEC/w==")), [0, 1, 2, 255]);
  assert.deepEqual(Array.from(MF.hexTable("00ff10")), [0, 255, 16]);
});

test("named views point as in meshforge.render.camera", () => {
  assert.deepEqual(MF.viewDirection("front", "y").direction, [0, 0, 1]);
  const top = MF.viewDirection("top", "y");
  assert.deepEqual(top.up, [0, 0, -1]);
  const zUp = MF.viewDirection("front", "z");
  closeVector(zUp.direction, [0, -1, 0], 1e-12, "front, z up");
  closeVector(zUp.up, [0, 0, 1], 1e-12, "up, z up");
  assert.throws(() => MF.viewDirection("sideways", "y"));
});
