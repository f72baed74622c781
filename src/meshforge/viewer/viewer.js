/* meshforge viewer: one or two meshes in WebGL2, hand-written, no dependencies, works offline.
 *
 * Geometry arrives as texture rows (see meshforge/viewer/_scene.py) and is drawn by "vertex
 * pulling": the vertex shader fetches its triangle and corner from textures by gl_VertexID, so
 * per-face fields and the wireframe need no duplicated vertices.  The camera conventions, the
 * fitted views, the lighting and the wireframe rule are those of meshforge.render, so a page
 * and a software render of the same mesh agree pixel for pixel in outline.
 *
 * The first part (MF) is plain math and data handling, tested by tests/js/viewer.test.js under
 * node; the second part runs only in a browser.
 */
"use strict";

const MF = (function () {
  const VIEWS = {
    front: [0, 0, 1], back: [0, 0, -1], right: [1, 0, 0], left: [-1, 0, 0],
    top: [0, 1, 0], bottom: [0, -1, 0], iso: [1, 0.8, 1.3], "iso-back": [-1, 0.8, -1.3],
  };
  const FIT_MARGIN = 0.92;

  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => Math.sqrt(dot(a, a));
  const normalize = (a) => scale(a, 1 / norm(a));

  /* Rodrigues: v rotated by angle about the unit axis k. */
  function rotate(v, k, angle) {
    const c = Math.cos(angle), s = Math.sin(angle);
    return add(add(scale(v, c), scale(cross(k, v), s)), scale(k, dot(k, v) * (1 - c)));
  }

  /* Unit direction from the target to the eye of a named view, and the up vector (as render.camera). */
  function viewDirection(view, up) {
    if (!(view in VIEWS)) throw new Error(`unknown view ${view}`);
    let direction = normalize(VIEWS[view]);
    let upVector = [0, 1, 0];
    if (view === "top") upVector = [0, 0, -1];
    if (view === "bottom") upVector = [0, 0, 1];
    if (up === "z") {  // +y -> +z, +z -> -y
      const turn = (v) => [v[0], -v[2], v[1]];
      direction = turn(direction);
      upVector = turn(upVector);
    }
    return { direction, up: upVector };
  }

  /* Rows right, true up, forward of a camera {eye, target, up}. */
  function frame(camera) {
    const forward = normalize(sub(camera.target, camera.eye));
    const right = normalize(cross(forward, camera.up));
    return { right, up: cross(right, forward), forward };
  }

  /* The camera of a named view showing every point of the Float32Arrays in `clouds` (x, y, z
   * triples, `counts[i]` points each), as meshforge.render.fit_camera. */
  function fitCamera(clouds, counts, view, up, aspect, projection, fov) {
    const low = [Infinity, Infinity, Infinity], high = [-Infinity, -Infinity, -Infinity];
    let total = 0;
    clouds.forEach((points, c) => {
      for (let i = 0; i < counts[c]; i++) {
        for (let k = 0; k < 3; k++) {
          const x = points[3 * i + k];
          if (x < low[k]) low[k] = x;
          if (x > high[k]) high[k] = x;
        }
      }
      total += counts[c];
    });
    if (total === 0) { low.fill(0); high.fill(0); }
    const target = scale(add(low, high), 0.5);
    const { direction, up: upVector } = viewDirection(view, up);
    const f = frame({ eye: add(target, direction), target, up: upVector });
    const tangent = Math.tan((fov * Math.PI) / 360) * FIT_MARGIN;
    let extentX = 0, extentY = 0, zMax = -Infinity, needed = -Infinity;
    const perspective = projection === "perspective";
    clouds.forEach((points, c) => {
      for (let i = 0; i < counts[c]; i++) {
        const d = [points[3 * i] - target[0], points[3 * i + 1] - target[1], points[3 * i + 2] - target[2]];
        const x = Math.abs(dot(d, f.right)), y = Math.abs(dot(d, f.up)), z = dot(d, direction);
        if (x > extentX) extentX = x;
        if (y > extentY) extentY = y;
        if (z > zMax) zMax = z;
        if (perspective) needed = Math.max(needed, z + Math.max(x / (tangent * aspect), y / tangent));
      }
    });
    if (total === 0) zMax = 0;
    const extent = Math.max(extentX / aspect, extentY, 1e-12 * Math.max(1, ...target.map(Math.abs)));
    const camera = { target, up: upVector, fov, projection, height: 2 };
    if (!perspective) {
      camera.height = (2 * extent) / FIT_MARGIN;
      let depth = 0;
      clouds.forEach((points, c) => {
        for (let i = 0; i < counts[c]; i++) {
          const d = [points[3 * i] - target[0], points[3 * i + 1] - target[1], points[3 * i + 2] - target[2]];
          depth = Math.max(depth, Math.abs(dot(d, direction)));
        }
      });
      camera.eye = add(target, scale(direction, depth + extent + camera.height));
      return camera;
    }
    const distance = Math.max(needed, zMax + 0.1 * extent, extent / tangent);
    camera.eye = add(target, scale(direction, distance));
    return camera;
  }

  /* Column-major 4x4 matrices as WebGL expects them. */
  function viewMatrix(camera) {
    const { right: r, up: u, forward: f } = frame(camera);
    const e = camera.eye;
    return new Float32Array([
      r[0], u[0], -f[0], 0,
      r[1], u[1], -f[1], 0,
      r[2], u[2], -f[2], 0,
      -dot(r, e), -dot(u, e), dot(f, e), 1,
    ]);
  }

  function projectionMatrix(camera, aspect, near, far) {
    if (camera.projection === "orthographic") {
      const h = camera.height / 2, w = h * aspect;
      return new Float32Array([
        1 / w, 0, 0, 0, 0, 1 / h, 0, 0, 0, 0, -2 / (far - near), 0, 0, 0, -(far + near) / (far - near), 1,
      ]);
    }
    const t = 1 / Math.tan((camera.fov * Math.PI) / 360);
    return new Float32Array([
      t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (far + near) / (near - far), -1, 0, 0, (2 * far * near) / (near - far), 0,
    ]);
  }

  /* Near and far planes around a bounding sphere (centre, radius) seen from the camera. */
  function clipRange(camera, centre, radius) {
    const f = frame(camera);
    const depth = dot(sub(centre, camera.eye), f.forward);
    const far = depth + 1.5 * radius + 1e-9;
    const near = camera.projection === "orthographic" ? Math.max(depth - 1.5 * radius, 1e-6 * far)
      : Math.max(depth - 1.5 * radius, far * 1e-4);
    return { near, far };
  }

  /* (column, row, depth) of a point in a width x height image, as Camera.project in Python. */
  function projectPoint(camera, point, width, height) {
    const f = frame(camera);
    const d = sub(point, camera.eye);
    const x = dot(d, f.right), y = dot(d, f.up), depth = dot(d, f.forward);
    const aspect = width / height;
    let nx, ny;
    if (camera.projection === "perspective") {
      const t = Math.tan((camera.fov * Math.PI) / 360);
      nx = x / (depth * t * aspect);
      ny = y / (depth * t);
    } else {
      nx = x / ((camera.height / 2) * aspect);
      ny = y / (camera.height / 2);
    }
    return [(nx + 1) * 0.5 * width, (1 - ny) * 0.5 * height, depth];
  }

  /* Turn the eye about the target: `yaw` about the camera's up axis, `pitch` about its right axis. */
  function orbit(camera, yaw, pitch) {
    const f = frame(camera);
    let offset = sub(camera.eye, camera.target);
    offset = rotate(offset, f.up, -yaw);
    const right = normalize(cross(scale(offset, -1), f.up));
    offset = rotate(offset, right, -pitch);
    const up = normalize(cross(right, scale(offset, -1)));
    return { ...camera, eye: add(camera.target, offset), up };
  }

  /* Slide eye and target across the view by (dx, dy) pixels of a viewport `pixels` tall. */
  function pan(camera, dx, dy, pixels) {
    const f = frame(camera);
    const distance = norm(sub(camera.eye, camera.target));
    const visible = camera.projection === "orthographic" ? camera.height
      : 2 * distance * Math.tan((camera.fov * Math.PI) / 360);
    const move = add(scale(f.right, (-dx / pixels) * visible), scale(f.up, (dy / pixels) * visible));
    return { ...camera, eye: add(camera.eye, move), target: add(camera.target, move) };
  }

  /* Move the eye towards the target by `factor` (< 1 closer); orthographic views scale their height. */
  function zoom(camera, factor) {
    if (camera.projection === "orthographic") return { ...camera, height: camera.height * factor };
    const offset = scale(sub(camera.eye, camera.target), factor);
    return { ...camera, eye: add(camera.target, offset) };
  }

  function hexTable(hex) {
    const bytes = new Uint8Array(hex.length / 2);
    for (let i = 0; i < bytes.length; i++) bytes[i] = parseInt(hex.substr(2 * i, 2), 16);
    return bytes;
  }

  function base64ToBytes(text) {
    if (typeof atob === "function") {
      const binary = atob(text);
      const bytes = new Uint8Array(binary.length);
      for (let i = 0; i < binary.length; i++) bytes[i] = binary.charCodeAt(i);
      return bytes;
    }
    return new Uint8Array(Buffer.from(text, "base64"));
  }

  async function gunzip(bytes) {
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }

  /* Python's f"{x:.3g}" for the colour-bar labels. */
  function formatNumber(x) {
    if (x === 0 || !isFinite(x)) return x === 0 ? "0" : String(x);
    const exponent = Math.floor(Math.log10(Math.abs(Number(x.toPrecision(3)))));
    if (exponent < -4 || exponent >= 3) {
      const [mantissa, power] = x.toExponential(2).split("e");
      const m = String(Number(mantissa));
      const p = Number(power);
      return `${m}e${p < 0 ? "-" : "+"}${String(Math.abs(p)).padStart(2, "0")}`;
    }
    return String(Number(x.toPrecision(3)));
  }

  return {
    VIEWS, FIT_MARGIN, sub, add, scale, dot, cross, norm, normalize, rotate, viewDirection, frame, fitCamera,
    viewMatrix, projectionMatrix, clipRange, projectPoint, orbit, pan, zoom, hexTable, base64ToBytes, gunzip,
    formatNumber,
  };
})();

if (typeof module === "object" && module.exports) module.exports = MF;

/* ------------------------------------------------------------------------------ the page */

const MF_VERTEX_SHADER = `#version 300 es
precision highp float;
precision highp int;
precision highp usampler2D;
uniform usampler2D uTriangles;
uniform highp sampler2D uPositions;
uniform mediump sampler2D uNormals;
uniform highp sampler2D uField;
uniform mat4 uView;
uniform mat4 uProjection;
uniform vec2 uViewport;
uniform bool uEdges;
uniform int uFieldMode;  // 0 none, 1 vertex value, 2 face value, 3 vertex rgb, 4 face rgb
uniform int uTextureWidth;
out vec3 vViewPosition;
out vec3 vNormal;
out vec3 vBarycentric;
out float vValue;
out vec3 vColor;
flat out uint vMask;
flat out vec3 vSideLength;
flat out float vFaceValue;
flat out vec3 vFaceColor;

ivec2 texel(int i) { return ivec2(i % uTextureWidth, i / uTextureWidth); }
vec3 corner(int v) { return texelFetch(uPositions, texel(v), 0).xyz; }
vec2 pixels(vec3 p) {
  vec4 clip = uProjection * (uView * vec4(p, 1.0));
  return (clip.xy / clip.w * 0.5 + 0.5) * uViewport;
}

void main() {
  int t = gl_VertexID / 3;
  int k = gl_VertexID - 3 * t;
  uvec4 triangle = texelFetch(uTriangles, texel(t), 0);
  int corners[3] = int[3](int(triangle.x), int(triangle.y), int(triangle.z));
  int v = corners[k];
  vec4 viewPosition = uView * vec4(corner(v), 1.0);
  gl_Position = uProjection * viewPosition;
  vViewPosition = viewPosition.xyz;
  vNormal = mat3(uView) * texelFetch(uNormals, texel(v), 0).xyz;
  vBarycentric = vec3(k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0);
  vMask = triangle.w;
  vSideLength = vec3(0.0);
  if (uEdges) {  // side lengths on screen, to fade the lines of small triangles
    vec2 s0 = pixels(corner(corners[0])), s1 = pixels(corner(corners[1])), s2 = pixels(corner(corners[2]));
    vSideLength = vec3(distance(s0, s1), distance(s1, s2), distance(s2, s0));
  }
  vValue = 0.0; vFaceValue = 0.0; vColor = vec3(0.0); vFaceColor = vec3(0.0);
  if (uFieldMode == 1) vValue = texelFetch(uField, texel(v), 0).r;
  if (uFieldMode == 2) vFaceValue = texelFetch(uField, texel(t), 0).r;
  if (uFieldMode == 3) vColor = texelFetch(uField, texel(v), 0).rgb;
  if (uFieldMode == 4) vFaceColor = texelFetch(uField, texel(t), 0).rgb;
}`;

const MF_FRAGMENT_SHADER = `#version 300 es
precision highp float;
precision highp int;
uniform int uShading;  // 0 smooth, 1 flat
uniform int uFieldMode;
uniform vec2 uRange;
uniform sampler2D uColormap;
uniform vec3 uBase;
uniform vec3 uLight;
uniform vec3 uHalf;
uniform vec4 uMaterial;  // ambient, diffuse, specular, shininess
uniform bool uEdges;
uniform float uHalfWidth;
uniform vec3 uEdgeColor;
uniform vec2 uEdgeFade;
uniform bool uUseBack;
uniform vec3 uBackColor;
in vec3 vViewPosition;
in vec3 vNormal;
in vec3 vBarycentric;
in float vValue;
in vec3 vColor;
flat in uint vMask;
flat in vec3 vSideLength;
flat in float vFaceValue;
flat in vec3 vFaceColor;
out vec4 outColor;

float ink(float away, float sideLength) {
  float cover = clamp(uHalfWidth + 0.5 - away, 0.0, 1.0);
  float fade = (sideLength / (2.0 * uHalfWidth) - uEdgeFade.x) / (uEdgeFade.y - uEdgeFade.x);
  return cover * clamp(fade, 0.0, 1.0);
}

void main() {
  vec3 n;
  if (uShading == 1) {
    n = normalize(cross(dFdx(vViewPosition), dFdy(vViewPosition)));  // faces the eye
  } else {
    n = normalize(vNormal);
    if (!gl_FrontFacing) n = -n;
  }
  float diffuse = max(dot(n, uLight), 0.0);
  float specular = pow(max(dot(n, uHalf), 0.0), uMaterial.w);
  vec3 color = uBase;
  if (uUseBack && !gl_FrontFacing) {
    color = uBackColor;
  } else if (uFieldMode == 1 || uFieldMode == 2) {
    float value = uFieldMode == 1 ? vValue : vFaceValue;
    if (isnan(value)) {
      color = vec3(0.6);
    } else {
      float t = clamp((value - uRange.x) / (uRange.y - uRange.x), 0.0, 1.0);
      color = texture(uColormap, vec2((floor(t * 255.0 + 0.5) + 0.5) / 256.0, 0.5)).rgb;
    }
  } else if (uFieldMode == 3) {
    color = vColor;
  } else if (uFieldMode == 4) {
    color = vFaceColor;
  }
  color = min(color * (uMaterial.x + uMaterial.y * diffuse) + uMaterial.z * specular, vec3(1.0));
  if (uEdges && vMask != 0u) {
    // distance in pixels to the side opposite each corner; side k runs from corner k to k + 1
    vec3 away = vBarycentric / max(fwidth(vBarycentric), vec3(1e-6));
    float a = 0.0;
    if ((vMask & 1u) != 0u) a = max(a, ink(away.z, vSideLength.x));
    if ((vMask & 2u) != 0u) a = max(a, ink(away.x, vSideLength.y));
    if ((vMask & 4u) != 0u) a = max(a, ink(away.y, vSideLength.z));
    color = mix(color, uEdgeColor, a);
  }
  outColor = vec4(color, 1.0);
}`;

/* Where the page's data come from: the server (fetch) or the page itself (--static). */
class MFHttpSource {
  async json(path) {
    const response = await fetch(path);
    if (!response.ok) throw new Error(`${path}: ${await response.text()}`);
    return response.json();
  }
  async bytes(path) {
    const response = await fetch(path);
    if (!response.ok) throw new Error(`${path}: ${await response.text()}`);
    return new Uint8Array(await response.arrayBuffer());
  }
}

class MFEmbeddedSource {
  constructor(data) { this.data = data; }
  async json(path) {
    if (!(path in this.data.json)) throw new Error(`${path} is not in this page`);
    return this.data.json[path];
  }
  async bytes(path) {
    if (!(path in this.data.binary)) throw new Error(`${path} is not in this page`);
    return MF.gunzip(MF.base64ToBytes(this.data.binary[path]));
  }
}

class MFViewer {
  constructor(canvas, source, options) {
    this.canvas = canvas;
    this.source = source;
    this.options = options;
    this.state = { current: 0, side: false, shading: "smooth", edges: false, field: "", back: false };
    this.meshes = [];
    this.fields = {};
    this.pending = false;
    this.frames = 0;
    const gl = canvas.getContext("webgl2", { antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw new Error("this browser has no WebGL2");
    this.gl = gl;
    this.program = this.compile();
    this.vao = gl.createVertexArray();
    this.colormaps = {};
  }

  compile() {
    const gl = this.gl;
    const shader = (kind, text) => {
      const s = gl.createShader(kind);
      gl.shaderSource(s, text);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const program = gl.createProgram();
    gl.attachShader(program, shader(gl.VERTEX_SHADER, MF_VERTEX_SHADER));
    gl.attachShader(program, shader(gl.FRAGMENT_SHADER, MF_FRAGMENT_SHADER));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
    this.uniforms = {};
    const count = gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS);
    for (let i = 0; i < count; i++) {
      const name = gl.getActiveUniform(program, i).name;
      this.uniforms[name] = gl.getUniformLocation(program, name);
    }
    return program;
  }

  texture(internal, format, type, data, width, rows) {
    const gl = this.gl;
    const limit = gl.getParameter(gl.MAX_TEXTURE_SIZE);
    if (rows > limit) throw new Error(`the mesh needs ${rows} texture rows; this browser allows ${limit}`);
    const t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    gl.texImage2D(gl.TEXTURE_2D, 0, internal, width, rows, 0, format, type, data);
    for (const p of [gl.TEXTURE_MIN_FILTER, gl.TEXTURE_MAG_FILTER]) gl.texParameteri(gl.TEXTURE_2D, p, gl.NEAREST);
    for (const p of [gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T]) gl.texParameteri(gl.TEXTURE_2D, p, gl.CLAMP_TO_EDGE);
    return t;
  }

  async load() {
    const gl = this.gl;
    this.meta = await this.source.json("scene.json");
    const width = this.meta.texture_width;
    const loaded = await Promise.all(this.meta.meshes.map(async (mesh, i) => {
      const [positions, normals, triangles] = await Promise.all(
        ["positions", "normals", "triangles"].map((name) => this.source.bytes(`mesh/${i}/${name}`)));
      return { mesh, positions, normals, triangles };
    }));
    this.timings = { dataMs: performance.now() };
    for (const { mesh, positions, normals, triangles } of loaded) {
      const p = new Float32Array(positions.buffer, positions.byteOffset, positions.byteLength / 4);
      const rows = (bytes, texelBytes) => bytes.byteLength / texelBytes / width;
      this.meshes.push({
        ...mesh,
        points: p,
        positionTexture: this.texture(gl.RGB32F, gl.RGB, gl.FLOAT, p, width, rows(positions, 12)),
        normalTexture: this.texture(gl.RGB8_SNORM, gl.RGB, gl.BYTE,
          new Int8Array(normals.buffer, normals.byteOffset, normals.byteLength), width, rows(normals, 3)),
        triangleTexture: this.texture(gl.RGBA32UI, gl.RGBA_INTEGER, gl.UNSIGNED_INT,
          new Uint32Array(triangles.buffer, triangles.byteOffset, triangles.byteLength / 4), width,
          rows(triangles, 16)),
      });
    }
    for (const [name, hex] of Object.entries(this.meta.colormaps)) {
      this.colormaps[name] = this.texture(gl.RGB8, gl.RGB, gl.UNSIGNED_BYTE, MF.hexTable(hex), 256, 1);
    }
    this.timings.uploadMs = performance.now();
    this.bounds();
    this.resetView(this.options.view || this.meta.view.name);
  }

  bounds() {
    const low = [Infinity, Infinity, Infinity], high = [-Infinity, -Infinity, -Infinity];
    for (const m of this.meshes) {
      for (let i = 0; i < m.vertices; i++) {
        for (let k = 0; k < 3; k++) {
          const x = m.points[3 * i + k];
          if (x < low[k]) low[k] = x;
          if (x > high[k]) high[k] = x;
        }
      }
    }
    if (!isFinite(low[0])) { low.fill(0); high.fill(0); }
    this.centre = MF.scale(MF.add(low, high), 0.5);
    this.radius = Math.max(0.5 * MF.norm(MF.sub(high, low)), 1e-9);
  }

  layout() {
    const ratio = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(this.canvas.clientWidth * ratio));
    const h = Math.max(1, Math.round(this.canvas.clientHeight * ratio));
    if (this.canvas.width !== w || this.canvas.height !== h) { this.canvas.width = w; this.canvas.height = h; }
    const panels = this.state.side && this.meshes.length === 2 ? 2 : 1;
    const panelWidth = Math.floor(w / panels);
    return { w, h, panels, panelWidth };
  }

  resetView(view) {
    this.viewName = view;
    const { h, panelWidth } = this.layout();
    const v = this.meta.view;
    this.camera = MF.fitCamera(this.meshes.map((m) => m.points), this.meshes.map((m) => m.vertices), view, v.up,
      panelWidth / h, v.projection, v.fov);
    this.request();
  }

  async setField(name) {
    this.state.field = name;
    if (name && !(name in this.fields)) {
      const meta = await this.source.json(`field/${name}.json`);
      const width = this.meta.texture_width;
      const channels = meta.kind === "rgb" ? 3 : 1;
      const textures = await Promise.all(this.meshes.map(async (m, i) => {
        const bytes = await this.source.bytes(`field/${name}/${i}`);
        const values = new Float32Array(bytes.buffer, bytes.byteOffset, bytes.byteLength / 4);
        const rows = values.length / channels / width;
        const gl = this.gl;
        return channels === 3 ? this.texture(gl.RGB32F, gl.RGB, gl.FLOAT, values, width, rows)
          : this.texture(gl.R32F, gl.RED, gl.FLOAT, values, width, rows);
      }));
      this.fields[name] = { ...meta, textures };
    }
    this.request();
    return this.fields[name];
  }

  request() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => { this.pending = false; this.draw(); });
  }

  draw() {
    const gl = this.gl;
    const { h, panels, panelWidth } = this.layout();
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.clearColor(1, 1, 1, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.disable(gl.CULL_FACE);
    gl.useProgram(this.program);
    gl.bindVertexArray(this.vao);
    const u = this.uniforms;
    const light = this.meta.lighting;
    const l = MF.normalize(light.light);
    gl.uniform3fv(u.uLight, l);
    gl.uniform3fv(u.uHalf, MF.normalize(MF.add(l, [0, 0, 1])));
    gl.uniform4f(u.uMaterial, light.ambient, light.diffuse, light.specular, light.shininess);
    gl.uniform3fv(u.uBase, this.meta.style.surface);
    gl.uniform3fv(u.uEdgeColor, this.meta.style.edge);
    gl.uniform2fv(u.uEdgeFade, this.meta.style.edge_fade);
    gl.uniform3fv(u.uBackColor, this.meta.style.back);
    gl.uniform1i(u.uUseBack, this.state.back ? 1 : 0);
    gl.uniform1i(u.uShading, this.state.shading === "flat" ? 1 : 0);
    gl.uniform1i(u.uEdges, this.state.edges ? 1 : 0);
    gl.uniform1f(u.uHalfWidth, 0.5 * (window.devicePixelRatio || 1));
    gl.uniform1i(u.uTextureWidth, this.meta.texture_width);
    const field = this.state.field ? this.fields[this.state.field] : null;
    const aspect = panelWidth / h;
    const { near, far } = MF.clipRange(this.camera, this.centre, this.radius);
    gl.uniformMatrix4fv(u.uView, false, MF.viewMatrix(this.camera));
    gl.uniformMatrix4fv(u.uProjection, false, MF.projectionMatrix(this.camera, aspect, near, far));
    gl.uniform2f(u.uViewport, panelWidth, h);
    const shown = panels === 2 ? [0, 1] : [this.state.current];
    shown.forEach((index, slot) => {
      const mesh = this.meshes[index];
      gl.viewport(slot * panelWidth, 0, panelWidth, h);
      const bind = (unit, texture, name) => {
        gl.activeTexture(gl.TEXTURE0 + unit);
        gl.bindTexture(gl.TEXTURE_2D, texture);
        gl.uniform1i(u[name], unit);
      };
      bind(0, mesh.triangleTexture, "uTriangles");
      bind(1, mesh.positionTexture, "uPositions");
      bind(2, mesh.normalTexture, "uNormals");
      let mode = 0;
      if (field) {
        mode = { vertex: { values: 1, rgb: 3 }, face: { values: 2, rgb: 4 } }[field.where][field.kind];
        bind(3, field.textures[index], "uField");
        bind(4, this.colormaps[field.colormap], "uColormap");
        gl.uniform2f(u.uRange, field.range[0], field.range[1]);
      } else {
        bind(3, mesh.positionTexture, "uField");  // a float texture bound for the unused sampler
        bind(4, this.colormaps[Object.keys(this.colormaps)[0]], "uColormap");
      }
      gl.uniform1i(u.uFieldMode, mode);
      gl.drawArrays(gl.TRIANGLES, 0, 3 * mesh.triangles);
    });
    this.frames += 1;
    if (this.onframe) this.onframe(this);
  }
}

/* The controls around the canvas; everything the page shows besides the picture. */
function mfStart() {
  const data = document.getElementById("meshforge-data");
  const source = data ? new MFEmbeddedSource(JSON.parse(data.textContent)) : new MFHttpSource();
  const params = new URLSearchParams(location.search);
  const canvas = document.getElementById("mf-canvas");
  const element = (id) => document.getElementById(id);
  if (params.get("ui") === "0") document.body.classList.add("bare");
  const ready = (async () => {
    const viewer = new MFViewer(canvas, source, { view: params.get("view") });
    await viewer.load();
    wire(viewer);
    await new Promise((resolve) => {
      viewer.onframe = () => {
        const pixel = new Uint8Array(4);
        viewer.gl.readPixels(0, 0, 1, 1, viewer.gl.RGBA, viewer.gl.UNSIGNED_BYTE, pixel);  // waits for the frame
        viewer.onframe = labels;
        labels(viewer);
        resolve();
      };
      viewer.request();
    });
    Object.assign(window.meshforge.timings, viewer.timings, { firstFrameMs: performance.now() });
    document.documentElement.dataset.state = "ready";
    loadInfo(viewer);
    return viewer;
  })();
  window.meshforge = { ready, timings: {} };
  ready.then((viewer) => { window.meshforge.viewer = viewer; }, (error) => {
    document.documentElement.dataset.state = "error";
    element("mf-error").textContent = `meshforge viewer: ${error.message}`;
    console.error(error);
  });

  function labels(viewer) {
    const two = viewer.meshes.length === 2;
    const side = two && viewer.state.side;
    const names = viewer.meshes.map((m) => m.label);
    element("mf-label-left").textContent = side ? names[0] : names[viewer.state.current];
    element("mf-label-right").textContent = side ? names[1] : "";
    document.body.classList.toggle("side", side);
    element("mf-toggle").textContent = two ? `showing: ${names[viewer.state.current]}` : names[0];
    const field = viewer.state.field ? viewer.fields[viewer.state.field] : null;
    const bar = element("mf-bar");
    bar.hidden = !(field && field.kind === "values");
    if (!bar.hidden) {
      const table = MF.hexTable(viewer.meta.colormaps[field.colormap]);
      const stops = [];
      for (let i = 0; i <= 16; i++) {
        const k = Math.round(((16 - i) / 16) * 255);
        stops.push(`rgb(${table[3 * k]},${table[3 * k + 1]},${table[3 * k + 2]}) ${(100 * i) / 16}%`);
      }
      element("mf-bar-colors").style.background = `linear-gradient(${stops.join(",")})`;
      element("mf-bar-title").textContent = field.title;
      element("mf-bar-high").textContent = MF.formatNumber(field.range[1]);
      element("mf-bar-mid").textContent = MF.formatNumber(0.5 * (field.range[0] + field.range[1]));
      element("mf-bar-low").textContent = MF.formatNumber(field.range[0]);
    }
    showInfo(viewer);
  }

  function wire(viewer) {
    const two = viewer.meshes.length === 2;
    element("mf-toggle").disabled = !two;
    element("mf-side").disabled = !two;
    const select = element("mf-field");
    for (const name of viewer.meta.fields) {
      const option = document.createElement("option");
      option.value = name;
      option.textContent = viewer.meta.field_titles[name] || name;
      select.appendChild(option);
    }
    const views = element("mf-view");
    for (const name of viewer.meta.view.views) {
      const option = document.createElement("option");
      option.value = option.textContent = name;
      views.appendChild(option);
    }
    views.value = viewer.viewName;
    const toggle = () => { if (two) { viewer.state.current = 1 - viewer.state.current; viewer.request(); } };
    const side = (on) => { viewer.state.side = on; element("mf-side").checked = on; viewer.resetView(viewer.viewName); };
    const edges = (on) => { viewer.state.edges = on; element("mf-edges").checked = on; viewer.request(); };
    const shading = (kind) => { viewer.state.shading = kind; element("mf-shading").value = kind; viewer.request(); };
    const status = (text) => { element("mf-status").textContent = text; };
    const collapse = () => document.body.classList.toggle("collapsed");
    element("mf-collapse").addEventListener("click", collapse);
    element("mf-toggle").addEventListener("click", toggle);
    element("mf-side").addEventListener("change", (e) => side(e.target.checked));
    element("mf-edges").addEventListener("change", (e) => edges(e.target.checked));
    element("mf-back").addEventListener("change", (e) => { viewer.state.back = e.target.checked; viewer.request(); });
    element("mf-shading").addEventListener("change", (e) => shading(e.target.value));
    element("mf-reset").addEventListener("click", () => viewer.resetView(views.value));
    views.addEventListener("change", () => viewer.resetView(views.value));
    select.addEventListener("change", async () => {
      status(select.value ? "computing…" : "");
      try {
        await viewer.setField(select.value);
        status("");
      } catch (error) {
        viewer.state.field = "";
        select.value = "";
        status(error.message);
        console.warn(error);
      }
    });
    window.addEventListener("keydown", (e) => {
      if (e.target.tagName === "SELECT" || e.target.tagName === "INPUT") return;
      if (e.key === "t") toggle();
      else if (e.key === "s" && two) side(!viewer.state.side);
      else if (e.key === "w") edges(!viewer.state.edges);
      else if (e.key === "f") shading(viewer.state.shading === "flat" ? "smooth" : "flat");
      else if (e.key === "r") viewer.resetView(views.value);
      else if (e.key === "h") collapse();
    });
    window.addEventListener("resize", () => viewer.request());
    let drag = null;
    canvas.addEventListener("contextmenu", (e) => e.preventDefault());
    canvas.addEventListener("pointerdown", (e) => {
      drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey };
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener("pointermove", (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag.x = e.clientX;
      drag.y = e.clientY;
      viewer.camera = drag.pan ? MF.pan(viewer.camera, dx, dy, canvas.clientHeight)
        : MF.orbit(viewer.camera, (dx / canvas.clientHeight) * Math.PI, (dy / canvas.clientHeight) * Math.PI);
      viewer.request();
    });
    canvas.addEventListener("pointerup", () => { drag = null; });
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      viewer.camera = MF.zoom(viewer.camera, Math.exp(e.deltaY * 0.001));
      viewer.request();
    }, { passive: false });
  }

  async function loadInfo(viewer) {
    viewer.infos = [];
    for (let i = 0; i < viewer.meshes.length; i++) {
      try {
        viewer.infos[i] = await viewer.source.json(`info/${i}.json`);
      } catch (error) {
        viewer.infos[i] = { error: error.message };
      }
    }
    showInfo(viewer);
  }

  function showInfo(viewer) {
    const table = element("mf-info");
    if (!viewer.infos || viewer.infos.length < viewer.meshes.length) {
      table.textContent = "measuring…";
      return;
    }
    const columns = viewer.meshes.length === 2 ? [0, 1] : [0];
    const rows = [
      ["vertices", (r) => r.vertices], ["faces", (r) => r.faces], ["edges", (r) => r.edges],
      ["boundary loops", (r) => r.boundary_loops], ["components", (r) => r.components],
      ["non-manifold edges", (r) => r.nonmanifold_edges], ["non-manifold vertices", (r) => r.nonmanifold_vertices],
      ["oriented", (r) => (r.oriented ? "yes" : `no (${r.inconsistent_edges} edges)`)],
      ["closed", (r) => (r.closed ? "yes" : "no")],
      ["genus", (r) => (r.genus === null || r.genus === undefined ? "–" : r.genus.join(", "))],
      ["area", (r) => MF.formatNumber(r.geometry.area)],
      ["volume", (r) => (r.geometry.volume === null ? "–" : MF.formatNumber(r.geometry.volume))],
      ["bbox diagonal", (r) => MF.formatNumber(r.geometry.bbox_diagonal)],
      ["mean edge length", (r) => MF.formatNumber(r.geometry.edge_length_mean)],
      ["min angle", (r) => (r.quality.angle_min === undefined ? "–" : `${MF.formatNumber(r.quality.angle_min)}°`)],
      ["mean quality Q", (r) => (r.quality.q_mean === undefined ? "–" : MF.formatNumber(r.quality.q_mean))],
    ];
    const cell = (tag, text) => { const c = document.createElement(tag); c.textContent = text; return c; };
    table.textContent = "";
    const head = document.createElement("tr");
    head.appendChild(cell("th", ""));
    columns.forEach((i) => head.appendChild(cell("th", viewer.meshes[i].label)));
    table.appendChild(head);
    for (const [name, get] of rows) {
      const row = document.createElement("tr");
      row.appendChild(cell("td", name));
      columns.forEach((i) => {
        const r = viewer.infos[i];
        let text;
        try { text = r.error ? r.error : String(get(r)); } catch (error) { text = "–"; }
        row.appendChild(cell("td", text));
      });
      table.appendChild(row);
    }
  }
}

if (typeof window !== "undefined" && typeof document !== "undefined" && !window.MESHFORGE_NO_START) {
  if (document.readyState === "loading") window.addEventListener("DOMContentLoaded", mfStart);
  else mfStart();
}
