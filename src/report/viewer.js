// stardec viewer: WebGL 2, no dependencies. Reads the JSON block #stardec-data written by
// src/report/html.rs, draws the solid coloured by part (exploded view, part toggles, guards,
// skeleton, candidates, axis clipping plane revealing interior tets), and the ball map of a
// selected part in an inset, sliced by the same plane. State is mirrored in the URL hash
// (#clip=x,0.5,flip&explode=0.4&hide=1,2&select=0&edges=1&az=30&el=20) so a view can be shared.
// #status carries data-* attributes (counts of drawn faces) that the browser test checks.
(function () {
  'use strict';
  var t0 = performance.now();
  var $ = function (id) { return document.getElementById(id); };
  var statusEl = $('status');
  function setStatus(k, v) { statusEl.setAttribute('data-' + k, String(v)); }
  function fail(msg) {
    var m = $('message');
    m.textContent = msg;
    m.hidden = false;
    setStatus('state', 'error');
    setStatus('error', msg);
  }
  window.addEventListener('error', function (e) { fail('Viewer error: ' + e.message); });

  // ---------------------------------------------------------------- data
  function unpack(p) {
    if (!p) return null;
    var bin = atob(p.b), n = bin.length, u = new Uint8Array(n);
    for (var i = 0; i < n; i++) u[i] = bin.charCodeAt(i);
    switch (p.t) {
      case 'f32': return new Float32Array(u.buffer);
      case 'u8': return u;
      case 'u16': return new Uint16Array(u.buffer);
      case 'u32': return new Uint32Array(u.buffer);
    }
    throw new Error('unknown array type ' + p.t);
  }
  var D = JSON.parse($('stardec-data').textContent);
  var nParts = D.parts.length;

  // A tet mesh (or a bare surface) with a part per tet, its faces derived on demand.
  var TET_FACES = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
  function Solid(pos, keyPos, tets, part, btri, btet) {
    this.pos = pos;          // Float32Array, drawn positions
    this.keyPos = keyPos;    // Float32Array, positions the clipping plane is tested on
    this.tets = tets;        // vertex ids, 4 per tet (or null)
    this.part = part;        // part per tet (or null: all part 0)
    this.nt = tets ? tets.length / 4 : 0;
    this.btri = btri;        // boundary triangles (or null: derived from adjacency)
    this.btet = btet;        // tet of each boundary triangle
    this.key = null;
    this.nb = null;
  }
  Solid.prototype.partOf = function (t) { return this.part ? this.part[t] : 0; };
  // Tet centroids (the clipping key), computed in double and stored as float32.
  Solid.prototype.keys = function () {
    if (this.key) return this.key;
    var T = this.tets, P = this.keyPos, k = new Float32Array(3 * this.nt);
    for (var t = 0; t < this.nt; t++) {
      var a = 3 * T[4 * t], b = 3 * T[4 * t + 1], c = 3 * T[4 * t + 2], d = 3 * T[4 * t + 3];
      for (var j = 0; j < 3; j++) k[3 * t + j] = (P[a + j] + P[b + j] + P[c + j] + P[d + j]) * 0.25;
    }
    this.key = k;
    return k;
  };
  // Face neighbours by hashing sorted face keys: nb[4t+i] = tet across face i, or -1.
  Solid.prototype.adjacency = function () {
    if (this.nb) return this.nb;
    var T = this.tets, nf = 4 * this.nt, size = 1;
    while (size < 2 * nf) size *= 2;
    var mask = size - 1, table = new Int32Array(size).fill(-1);
    var fk = new Uint32Array(3 * nf), nb = new Int32Array(nf).fill(-1);
    for (var f = 0; f < nf; f++) {
      var t = f >> 2, F = TET_FACES[f & 3];
      var a = T[4 * t + F[0]], b = T[4 * t + F[1]], c = T[4 * t + F[2]], s;
      if (a > b) { s = a; a = b; b = s; }
      if (b > c) { s = b; b = c; c = s; }
      if (a > b) { s = a; a = b; b = s; }
      fk[3 * f] = a; fk[3 * f + 1] = b; fk[3 * f + 2] = c;
      var h = ((Math.imul(a, 73856093) ^ Math.imul(b, 19349663) ^ Math.imul(c, 83492791)) >>> 0) & mask;
      for (;;) {
        var e = table[h];
        if (e === -1) { table[h] = f; break; }
        if (fk[3 * e] === a && fk[3 * e + 1] === b && fk[3 * e + 2] === c) {
          if (nb[e] >= 0) throw new Error('face (' + a + ', ' + b + ', ' + c + ') is shared by more than two tets');
          nb[f] = e >> 2; nb[e] = t;
          break;
        }
        h = (h + 1) & mask;
      }
    }
    this.nb = nb;
    return nb;
  };
  Solid.prototype.hasBoundary = function () { return this.btri !== null || this.nt > 0; };

  // Triangle batches: 7 floats per vertex (position, key, part).
  function Batch() { this.data = new Float32Array(0); this.count = 0; this.buf = null; this.dirty = true; }
  function Builder(maxTris) { this.a = new Float32Array(21 * Math.max(1, maxTris)); this.n = 0; }
  Builder.prototype.push = function (P, v0, v1, v2, kx, ky, kz, part) {
    var a = this.a, o = 21 * this.n, vs = [v0, v1, v2];
    if (o + 21 > a.length) { var b = new Float32Array(a.length * 2); b.set(a); this.a = a = b; }
    for (var k = 0; k < 3; k++) {
      var v = 3 * vs[k];
      a[o] = P[v]; a[o + 1] = P[v + 1]; a[o + 2] = P[v + 2];
      a[o + 3] = kx; a[o + 4] = ky; a[o + 5] = kz; a[o + 6] = part;
      o += 7;
    }
    this.n++;
  };
  Builder.prototype.into = function (batch) {
    batch.data = this.a.subarray(0, 21 * this.n);
    batch.count = this.n;
    batch.dirty = true;
  };

  // Boundary of the solid (batch A).
  function buildBoundary(S, batch) {
    var P = S.pos, bld;
    if (S.btri) {
      var nb = S.btri.length / 3, B = S.btri;
      bld = new Builder(nb);
      var K = S.nt > 0 ? S.keys() : null, KP = S.keyPos;
      for (var f = 0; f < nb; f++) {
        var a = B[3 * f], b = B[3 * f + 1], c = B[3 * f + 2], kx, ky, kz, p = 0;
        if (K) {
          var t = S.btet[f];
          kx = K[3 * t]; ky = K[3 * t + 1]; kz = K[3 * t + 2]; p = S.partOf(t);
        } else {
          kx = Math.fround((KP[3 * a] + KP[3 * b] + KP[3 * c]) / 3);
          ky = Math.fround((KP[3 * a + 1] + KP[3 * b + 1] + KP[3 * c + 1]) / 3);
          kz = Math.fround((KP[3 * a + 2] + KP[3 * b + 2] + KP[3 * c + 2]) / 3);
        }
        bld.push(P, a, b, c, kx, ky, kz, p);
      }
    } else {
      var N = S.adjacency(), T = S.tets, Kt = S.keys();
      bld = new Builder(1024);
      for (var g = 0; g < 4 * S.nt; g++) {
        if (N[g] >= 0) continue;
        var tt = g >> 2, F = TET_FACES[g & 3];
        bld.push(P, T[4 * tt + F[0]], T[4 * tt + F[1]], T[4 * tt + F[2]],
          Kt[3 * tt], Kt[3 * tt + 1], Kt[3 * tt + 2], S.partOf(tt));
      }
    }
    bld.into(batch);
  }
  // Faces between different parts, one per side (batch B).
  function buildInterfaces(S, batch) {
    var bld = new Builder(1024);
    if (S.nt > 0 && S.part) {
      var N = S.adjacency(), T = S.tets, K = S.keys(), P = S.pos;
      for (var f = 0; f < 4 * S.nt; f++) {
        var n = N[f], t = f >> 2;
        if (n < 0 || S.part[n] === S.part[t]) continue;
        var F = TET_FACES[f & 3];
        bld.push(P, T[4 * t + F[0]], T[4 * t + F[1]], T[4 * t + F[2]],
          K[3 * t], K[3 * t + 1], K[3 * t + 2], S.part[t]);
      }
    }
    bld.into(batch);
  }
  // Faces of kept tets whose same-part neighbour is clipped away (batch C).
  function buildCut(S, batch, axis, d, flip) {
    var bld = new Builder(1024);
    if (S.nt > 0 && axis >= 0) {
      var N = S.adjacency(), T = S.tets, K = S.keys(), P = S.pos;
      var keep = function (t) { var k = K[3 * t + axis]; return flip ? k >= d : k <= d; };
      for (var t = 0; t < S.nt; t++) {
        if (!keep(t)) continue;
        var pt = S.partOf(t);
        for (var i = 0; i < 4; i++) {
          var n = N[4 * t + i];
          if (n < 0 || S.partOf(n) !== pt || keep(n)) continue;
          var F = TET_FACES[i];
          bld.push(P, T[4 * t + F[0]], T[4 * t + F[1]], T[4 * t + F[2]],
            K[3 * t], K[3 * t + 1], K[3 * t + 2], pt);
        }
      }
    }
    bld.into(batch);
  }

  // ---------------------------------------------------------------- math
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function norm(a) { var l = Math.sqrt(dot(a, a)); return l > 0 ? [a[0] / l, a[1] / l, a[2] / l] : a; }
  var FOV_Y = D.camera.fov_y_deg * Math.PI / 180, MARGIN = D.camera.margin;
  // Same as camera.rs: direction from the target to the eye, and the model's up vector.
  function eyeDirection(az, el, up) {
    az = az * Math.PI / 180;
    el = Math.max(-89, Math.min(89, el)) * Math.PI / 180;
    var h = Math.cos(el) * Math.sin(az), v = Math.sin(el), f = Math.cos(el) * Math.cos(az);
    return up === 'Z' ? [[h, -f, v], [0, 0, 1]] : [[h, v, f], [0, 1, 0]];
  }
  function frame(cam) {
    var ed = eyeDirection(cam.az, cam.el, cam.up), d = ed[0];
    var fwd = [-d[0], -d[1], -d[2]], right = norm(cross(fwd, ed[1])), up = cross(right, fwd);
    return { d: d, fwd: fwd, right: right, up: up };
  }
  // Smallest distance at which the points (x, y, z triples) fit in MARGIN of the frame, looking
  // at `target` (camera.rs::fit_points).
  function fitDistance(cam, pts, target, aspect) {
    var fr = frame(cam), ty = Math.tan(FOV_Y / 2), tx = ty * aspect, dist = 0;
    var R = fr.right, U = fr.up, F = fr.fwd, n = pts.length / 3, r = 0.5 * diag;
    for (var i = 0; i < n; i++) {
      var q0 = pts[3 * i] - target[0], q1 = pts[3 * i + 1] - target[1], q2 = pts[3 * i + 2] - target[2];
      var qf = q0 * F[0] + q1 * F[1] + q2 * F[2];
      var qr = Math.abs(q0 * R[0] + q1 * R[1] + q2 * R[2]), qu = Math.abs(q0 * U[0] + q1 * U[1] + q2 * U[2]);
      dist = Math.max(dist, qr / (MARGIN * tx) - qf, qu / (MARGIN * ty) - qf, 0.05 * r - qf);
    }
    return dist > 0 && isFinite(dist) ? dist : r / Math.min(tx, ty);
  }
  // Column-major view and projection matrices.
  function viewMatrix(cam) {
    var fr = frame(cam), t = cam.target;
    var eye = [t[0] + cam.dist * fr.d[0], t[1] + cam.dist * fr.d[1], t[2] + cam.dist * fr.d[2]];
    var r = fr.right, u = fr.up, b = fr.d;
    return new Float32Array([r[0], u[0], b[0], 0, r[1], u[1], b[1], 0, r[2], u[2], b[2], 0,
      -dot(r, eye), -dot(u, eye), -dot(b, eye), 1]);
  }
  function perspective(aspect, near, far) {
    var f = 1 / Math.tan(FOV_Y / 2);
    return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) / (near - far), -1,
      0, 0, 2 * far * near / (near - far), 0]);
  }
  function mul(a, b) {
    var o = new Float32Array(16);
    for (var c = 0; c < 4; c++) for (var r = 0; r < 4; r++) {
      var s = 0;
      for (var k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
      o[c * 4 + r] = s;
    }
    return o;
  }

  // ---------------------------------------------------------------- state
  var bmin = D.bbox.min, bmax = D.bbox.max;
  var diag = Math.hypot(bmax[0] - bmin[0], bmax[1] - bmin[1], bmax[2] - bmin[2]) || 1;
  var centre = [(bmin[0] + bmax[0]) / 2, (bmin[1] + bmax[1]) / 2, (bmin[2] + bmax[2]) / 2];
  var state = {
    explode: 0, guards: true, guardSize: 1, skeleton: true, candidates: false, edges: false,
    clipAxis: -1, clipT: 0.5, clipFlip: false, hidden: new Uint8Array(nParts), selected: -1,
    cam: { az: D.view.azimuth_deg, el: D.view.elevation_deg, up: D.view.up, target: centre.slice(), dist: 0, auto: true }
  };
  function readHash() {
    var h = location.hash.replace(/^#/, '');
    if (!h) return;
    h.split('&').forEach(function (kv) {
      var i = kv.indexOf('='), k = i < 0 ? kv : kv.slice(0, i), v = i < 0 ? '' : decodeURIComponent(kv.slice(i + 1));
      var num = parseFloat(v);
      if (k === 'explode' && isFinite(num)) state.explode = Math.max(0, Math.min(1.5, num));
      else if (k === 'clip') {
        var p = v.split(','), ax = 'xyz'.indexOf(p[0]);
        if (ax >= 0 && p[0].length === 1) {
          state.clipAxis = ax;
          if (p.length > 1 && isFinite(parseFloat(p[1]))) state.clipT = Math.max(0, Math.min(1, parseFloat(p[1])));
          state.clipFlip = p[2] === 'flip';
        }
      } else if (k === 'hide') {
        v.split(',').forEach(function (s) { var q = parseInt(s, 10); if (q >= 0 && q < nParts) state.hidden[q] = 1; });
      } else if (k === 'select' && isFinite(num)) state.selected = num | 0;
      else if (k === 'edges') state.edges = v !== '0';
      else if (k === 'guards') state.guards = v !== '0';
      else if (k === 'skeleton') state.skeleton = v !== '0';
      else if (k === 'candidates') state.candidates = v !== '0';
      else if (k === 'az' && isFinite(num)) state.cam.az = num;
      else if (k === 'el' && isFinite(num)) state.cam.el = num;
      else if (k === 'up' && (v === 'Y' || v === 'Z')) state.cam.up = v;
      else if (k === 'pick') state.pickAt = v.split(',').map(parseFloat);
    });
  }
  function writeHash() {
    var parts = [];
    if (state.explode > 0) parts.push('explode=' + state.explode);
    if (state.clipAxis >= 0) parts.push('clip=' + 'xyz'[state.clipAxis] + ',' + state.clipT + (state.clipFlip ? ',flip' : ''));
    var hid = [];
    for (var p = 0; p < nParts; p++) if (state.hidden[p]) hid.push(p);
    if (hid.length) parts.push('hide=' + hid.join(','));
    if (state.selected >= 0) parts.push('select=' + state.selected);
    if (state.edges) parts.push('edges=1');
    if (!state.guards) parts.push('guards=0');
    if (!state.skeleton) parts.push('skeleton=0');
    if (state.candidates) parts.push('candidates=1');
    try { history.replaceState(null, '', '#' + parts.join('&')); } catch (e) { /* file:// may refuse */ }
  }
  readHash();

  // ---------------------------------------------------------------- panel wiring
  var legendItems = Array.prototype.slice.call(document.querySelectorAll('#legend li[data-part]'));
  function syncPanel() {
    legendItems.forEach(function (li) {
      var p = +li.getAttribute('data-part'), cb = li.querySelector('input');
      if (cb) cb.checked = !state.hidden[p];
      li.classList.toggle('selected', p === state.selected);
    });
    $('explode').value = state.explode; $('explode-out').textContent = state.explode.toFixed(2);
    $('show-guards').checked = state.guards; $('guard-size').value = state.guardSize;
    $('show-skeleton').checked = state.skeleton; $('show-candidates').checked = state.candidates;
    $('show-edges').checked = state.edges; $('up').value = state.cam.up;
    $('clip-axis').value = state.clipAxis < 0 ? 'off' : 'xyz'[state.clipAxis];
    $('clip-offset').value = state.clipT; $('clip-out').textContent = state.clipT.toFixed(3);
    $('clip-flip').checked = state.clipFlip;
    var bp = $('ball-part');
    if (bp && !bp.disabled) bp.value = ballIndex(state.selected) >= 0 ? String(state.selected) : '-1';
  }

  // ---------------------------------------------------------------- WebGL
  var canvas = $('gl');
  var gl = null;
  try { gl = canvas.getContext('webgl2', { antialias: true, preserveDrawingBuffer: true }); } catch (e) { gl = null; }
  function ballIndex(p) {
    if (!D.balls || p < 0) return -1;
    for (var i = 0; i < D.balls.length; i++) if (D.balls[i].part === p) return i;
    return -1;
  }
  if (!gl) {
    fail('WebGL 2 is not available in this browser (it may be switched off or the graphics driver ' +
      'blocked), so the 3D view cannot be drawn. The numbers of the run are in the panel, and ' +
      'preview.png next to this file shows the model.');
    setStatus('state', 'no-webgl');
    syncPanel();
    return;
  }
  setStatus('webgl', 2);

  var L = D.light;
  function num(x) { return (+x).toFixed(5); }
  function vec(a) { return a.map(num).join(','); }
  var MESH_VS = '#version 300 es\nprecision highp float;precision highp int;\n' +
    'in vec3 aPos;in vec3 aKey;in float aPart;\n' +
    'uniform mat4 uMVP;uniform mat4 uMV;uniform highp sampler2D uParts;uniform int uPartsW;\n' +
    'uniform float uExplode;uniform int uAxis;uniform float uD;uniform int uFlip;\n' +
    'out vec3 vView;out vec3 vColor;out vec3 vBary;out vec3 vBall;flat out float vPart;\n' +
    'void main(){int p=int(aPart+0.5);ivec2 c0=ivec2(p%uPartsW,2*(p/uPartsW));\n' +
    ' vec4 o=texelFetch(uParts,c0,0);vec4 c=texelFetch(uParts,c0+ivec2(0,1),0);\n' +
    ' bool keep=o.w>0.5;\n' +
    ' if(uAxis>=0){float k=uAxis==0?aKey.x:(uAxis==1?aKey.y:aKey.z);keep=keep&&(uFlip==1?k>=uD:k<=uD);}\n' +
    ' if(!keep){gl_Position=vec4(2.0,2.0,2.0,1.0);return;}\n' +
    ' vec3 pos=aPos+uExplode*o.xyz;vec4 v=uMV*vec4(pos,1.0);vView=v.xyz;vColor=c.rgb;vBall=aPos;vPart=aPart;\n' +
    ' int k3=gl_VertexID%3;vBary=vec3(k3==0?1.0:0.0,k3==1?1.0:0.0,k3==2?1.0:0.0);\n' +
    ' gl_Position=uMVP*vec4(pos,1.0);}';
  var MESH_FS = '#version 300 es\nprecision highp float;\n' +
    'in vec3 vView;in vec3 vColor;in vec3 vBary;in vec3 vBall;flat in float vPart;\n' +
    'uniform int uMode;uniform int uEdges;uniform int uPick;uniform vec3 uTint;out vec4 frag;\n' +
    'void main(){if(uPick==1){float id=vPart+1.0;frag=vec4(mod(id,256.0)/255.0,mod(floor(id/256.0),256.0)/255.0,floor(id/65536.0)/255.0,1.0);return;}\n' +
    ' vec3 n=normalize(cross(dFdx(vView),dFdy(vView)));if(n.z<0.0)n=-n;\n' +
    ' float l=min(1.0,' + num(L.ambient) + '+' + num(L.key_weight) + '*max(dot(n,normalize(vec3(' + vec(L.key) + '))),0.0)+' +
    num(L.fill_weight) + '*max(dot(n,normalize(vec3(' + vec(L.fill) + '))),0.0));\n' +
    ' vec3 col=uMode==2?uTint:vColor;\n' +
    ' if(uMode==1){float r=length(vBall);col*=fract(r*8.0)<0.5?1.0:0.72;}\n' +
    ' if(uEdges==1){vec3 d=fwidth(vBary);vec3 a=smoothstep(vec3(0.0),d*1.3,vBary);col*=mix(0.45,1.0,min(min(a.x,a.y),a.z));}\n' +
    ' frag=vec4(col*l,1.0);}';
  var SPHERE_VS = '#version 300 es\nprecision highp float;precision highp int;\n' +
    'in vec3 aPos;in vec3 aCenter;in float aPart;\n' +
    'uniform mat4 uMVP;uniform mat4 uMV;uniform highp sampler2D uParts;uniform int uPartsW;\n' +
    'uniform float uExplode;uniform float uRadius;out vec3 vN;\n' +
    'void main(){vec3 off=vec3(0.0);if(aPart>=0.0){int p=int(aPart+0.5);vec4 o=texelFetch(uParts,ivec2(p%uPartsW,2*(p/uPartsW)),0);\n' +
    ' if(o.w<0.5){gl_Position=vec4(2.0,2.0,2.0,1.0);return;}off=uExplode*o.xyz;}\n' +
    ' vN=mat3(uMV)*aPos;gl_Position=uMVP*vec4(aCenter+off+uRadius*aPos,1.0);}';
  var SPHERE_FS = '#version 300 es\nprecision highp float;in vec3 vN;uniform vec4 uColor;uniform int uFlat;out vec4 frag;\n' +
    'void main(){vec3 n=normalize(vN);float l=uFlat==1?1.0:0.68+0.32*max(dot(n,normalize(vec3(' + vec(L.key) + '))),0.0);frag=vec4(uColor.rgb*l,uColor.a);}';
  var LINE_VS = '#version 300 es\nprecision highp float;in vec3 aPos;uniform mat4 uMVP;uniform float uSize;\n' +
    'void main(){gl_Position=uMVP*vec4(aPos,1.0);gl_PointSize=uSize;}';
  var LINE_FS = '#version 300 es\nprecision highp float;uniform vec4 uColor;out vec4 frag;void main(){frag=uColor;}';

  function compile(vs, fs) {
    function sh(type, src) {
      var s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error('shader: ' + gl.getShaderInfoLog(s));
      return s;
    }
    var p = gl.createProgram();
    gl.attachShader(p, sh(gl.VERTEX_SHADER, vs));
    gl.attachShader(p, sh(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error('program: ' + gl.getProgramInfoLog(p));
    var u = {}, n = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
    for (var i = 0; i < n; i++) { var name = gl.getActiveUniform(p, i).name; u[name] = gl.getUniformLocation(p, name); }
    return { p: p, u: u, a: function (name) { return gl.getAttribLocation(p, name); } };
  }
  var meshProg, sphereProg, lineProg;
  try {
    meshProg = compile(MESH_VS, MESH_FS);
    sphereProg = compile(SPHERE_VS, SPHERE_FS);
    lineProg = compile(LINE_VS, LINE_FS);
  } catch (e) {
    fail('The 3D view could not start: ' + e.message);
    return;
  }

  // Per-part data texture: row 2k = offset.xyz, visible; row 2k+1 = colour.rgb.
  function PartTexture(n) {
    this.n = Math.max(1, n);
    this.w = Math.min(this.n, 1024);
    this.h = 2 * Math.ceil(this.n / this.w);
    this.data = new Float32Array(4 * this.w * this.h);
    this.tex = gl.createTexture();
  }
  PartTexture.prototype.set = function (p, offset, visible, color) {
    var x = p % this.w, y = 2 * Math.floor(p / this.w), i = 4 * (y * this.w + x), j = i + 4 * this.w;
    this.data[i] = offset[0]; this.data[i + 1] = offset[1]; this.data[i + 2] = offset[2]; this.data[i + 3] = visible ? 1 : 0;
    this.data[j] = color[0] / 255; this.data[j + 1] = color[1] / 255; this.data[j + 2] = color[2] / 255; this.data[j + 3] = 1;
  };
  PartTexture.prototype.upload = function () {
    gl.bindTexture(gl.TEXTURE_2D, this.tex);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, this.w, this.h, 0, gl.RGBA, gl.FLOAT, this.data);
  };

  function upload(batch) {
    if (!batch.buf) batch.buf = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, batch.buf);
    gl.bufferData(gl.ARRAY_BUFFER, batch.data, gl.STATIC_DRAW);
    batch.dirty = false;
  }
  var vao = gl.createVertexArray();
  gl.bindVertexArray(vao);
  function drawBatch(batch) {
    if (batch.count === 0) return 0;
    if (batch.dirty) upload(batch);
    gl.bindBuffer(gl.ARRAY_BUFFER, batch.buf);
    var lp = meshProg.a('aPos'), lk = meshProg.a('aKey'), lq = meshProg.a('aPart');
    gl.enableVertexAttribArray(lp); gl.vertexAttribPointer(lp, 3, gl.FLOAT, false, 28, 0);
    if (lk >= 0) { gl.enableVertexAttribArray(lk); gl.vertexAttribPointer(lk, 3, gl.FLOAT, false, 28, 12); }
    if (lq >= 0) { gl.enableVertexAttribArray(lq); gl.vertexAttribPointer(lq, 1, gl.FLOAT, false, 28, 24); }
    gl.drawArrays(gl.TRIANGLES, 0, 3 * batch.count);
    return batch.count;
  }

  // ---- the main solid
  var positions = unpack(D.positions);
  var BALL_FIT = new Float32Array([-1, -1, -1, 1, -1, -1, -1, 1, -1, 1, 1, -1, -1, -1, 1, 1, -1, 1, -1, 1, 1, 1, 1, 1]).map(function (x) { return 0.8 * x; });
  // Points the view is fitted to: the vertices, or the corners of the moved part boxes.
  function fitPoints() {
    if (!(state.explode > 0)) return positions;
    var out = new Float32Array(24 * nParts);
    for (var p = 0; p < nParts; p++) {
      var b = D.parts[p].bbox, o = D.parts[p].offset;
      for (var k = 0; k < 8; k++) {
        out[24 * p + 3 * k] = (k & 1 ? b.max[0] : b.min[0]) + state.explode * o[0];
        out[24 * p + 3 * k + 1] = (k & 2 ? b.max[1] : b.min[1]) + state.explode * o[1];
        out[24 * p + 3 * k + 2] = (k & 4 ? b.max[2] : b.min[2]) + state.explode * o[2];
      }
    }
    return out;
  }
  var main = new Solid(positions, positions, unpack(D.tets), unpack(D.part_of_tet), unpack(D.boundary), unpack(D.boundary_tet));
  var mainA = new Batch(), mainB = new Batch(), mainC = new Batch();
  buildBoundary(main, mainA);
  var interfacesBuilt = false;
  var partTex = new PartTexture(nParts);
  function updateParts() {
    var e = state.explode > 0;
    for (var p = 0; p < nParts; p++) {
      var pd = D.parts[p];
      partTex.set(p, e ? pd.offset : [0, 0, 0], !state.hidden[p], pd.color);
    }
    partTex.upload();
  }
  var cutKey = '';
  function clipD() {
    var a = state.clipAxis;
    return Math.fround(bmin[a] + state.clipT * (bmax[a] - bmin[a]));
  }
  function needInterfaces() {
    if (state.explode > 0 || state.clipAxis >= 0) return true;
    for (var p = 0; p < nParts; p++) if (state.hidden[p]) return true;
    return false;
  }
  function updateGeometry() {
    if (main.nt > 0 && !interfacesBuilt && needInterfaces()) {
      buildInterfaces(main, mainB);
      interfacesBuilt = true;
      setStatus('interface-faces', mainB.count);
    }
    var key = state.clipAxis < 0 ? 'off' : state.clipAxis + ':' + clipD() + ':' + state.clipFlip;
    if (key !== cutKey) {
      cutKey = key;
      buildCut(main, mainC, state.clipAxis, state.clipAxis >= 0 ? clipD() : 0, state.clipFlip);
      setStatus('cut-faces', mainC.count);
      if (ball) buildCut(ball.solid, ball.C, state.clipAxis, state.clipAxis >= 0 ? clipD() : 0, state.clipFlip);
    }
  }

  // ---- guards, skeleton, candidates
  function icosphere() {
    var t = (1 + Math.sqrt(5)) / 2;
    var v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
      [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]].map(norm);
    var f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6],
      [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]];
    for (var s = 0; s < 2; s++) {
      var nf = [], mid = {};
      var m = function (a, b) {
        var k = a < b ? a + '_' + b : b + '_' + a;
        if (mid[k] === undefined) { mid[k] = v.length; v.push(norm([(v[a][0] + v[b][0]) / 2, (v[a][1] + v[b][1]) / 2, (v[a][2] + v[b][2]) / 2])); }
        return mid[k];
      };
      f.forEach(function (tr) {
        var a = m(tr[0], tr[1]), b = m(tr[1], tr[2]), c = m(tr[2], tr[0]);
        nf.push([tr[0], a, c], [tr[1], b, a], [tr[2], c, b], [a, b, c]);
      });
      f = nf;
    }
    f = f.map(function (tr) {
      var a = v[tr[0]], n = cross([v[tr[1]][0] - a[0], v[tr[1]][1] - a[1], v[tr[1]][2] - a[2]],
        [v[tr[2]][0] - a[0], v[tr[2]][1] - a[1], v[tr[2]][2] - a[2]]);
      return dot(n, a) > 0 ? tr : [tr[0], tr[2], tr[1]]; // counter-clockwise seen from outside
    });
    var out = new Float32Array(f.length * 9);
    f.forEach(function (tr, i) { for (var k = 0; k < 3; k++) for (var j = 0; j < 3; j++) out[9 * i + 3 * k + j] = v[tr[k]][j]; });
    return out;
  }
  var sphere = icosphere(), sphereBuf = gl.createBuffer();
  gl.bindBuffer(gl.ARRAY_BUFFER, sphereBuf);
  gl.bufferData(gl.ARRAY_BUFFER, sphere, gl.STATIC_DRAW);
  var guardPos = unpack(D.guards), nGuards = guardPos ? guardPos.length / 3 : 0, guardBuf = null;
  if (nGuards > 0) {
    var gi = new Float32Array(4 * nGuards);
    for (var g = 0; g < nGuards; g++) {
      gi[4 * g] = guardPos[3 * g]; gi[4 * g + 1] = guardPos[3 * g + 1]; gi[4 * g + 2] = guardPos[3 * g + 2];
      gi[4 * g + 3] = D.guard_part[g];
    }
    guardBuf = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, guardBuf);
    gl.bufferData(gl.ARRAY_BUFFER, gi, gl.STATIC_DRAW);
  }
  function lineBuffer(nodes, edges) {
    var n = edges ? edges.length : 0, a = new Float32Array(3 * n);
    for (var i = 0; i < n; i++) for (var j = 0; j < 3; j++) a[3 * i + j] = nodes[3 * edges[i] + j];
    var b = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, b);
    gl.bufferData(gl.ARRAY_BUFFER, a, gl.STATIC_DRAW);
    return { buf: b, count: n };
  }
  var skel = D.skeleton ? lineBuffer(unpack(D.skeleton.nodes), unpack(D.skeleton.edges)) : null;
  var candPos = unpack(D.candidates), cand = null;
  if (candPos && candPos.length) {
    cand = { buf: gl.createBuffer(), count: candPos.length / 3 };
    gl.bindBuffer(gl.ARRAY_BUFFER, cand.buf);
    gl.bufferData(gl.ARRAY_BUFFER, candPos, gl.STATIC_DRAW);
  }

  // ---- ball map of the selected part
  var ball = null;
  function selectBall(p) {
    var i = ballIndex(p);
    if (i < 0) { ball = null; $('inset').hidden = true; setStatus('ball-part', -1); return; }
    var B = D.balls[i], bpos = unpack(B.ball), mpos = unpack(B.positions), tets = unpack(B.tets);
    var s = new Solid(bpos, mpos, tets, null, null, null);
    var A = new Batch(), C = new Batch(), bad = new Batch();
    buildBoundary(s, A);
    var bld = new Builder(Math.max(1, 4 * B.bad.length));
    B.bad.forEach(function (t) {
      for (var k = 0; k < 4; k++) { var F = TET_FACES[k]; bld.push(bpos, tets[4 * t + F[0]], tets[4 * t + F[1]], tets[4 * t + F[2]], 0, 0, 0, 0); }
    });
    bld.into(bad);
    var tex = new PartTexture(1);
    tex.set(0, [0, 0, 0], true, D.parts[p].color);
    tex.upload();
    ball = { part: p, solid: s, A: A, C: C, bad: bad, tex: tex };
    buildCut(s, C, state.clipAxis, state.clipAxis >= 0 ? clipD() : 0, state.clipFlip);
    $('inset').hidden = false;
    $('inset-title').textContent = 'part ' + p + ' on the unit ball' +
      (B.inverted + B.flat > 0 ? ' · ' + B.inverted + ' inverted, ' + B.flat + ' flat tets (magenta)' : ' · no inverted tet');
    setStatus('ball-part', p);
    setStatus('ball-boundary-faces', A.count);
  }

  // ---------------------------------------------------------------- drawing
  var dirty = true, frames = 0;
  function setMeshUniforms(mvp, mv, tex, explode, axis) {
    gl.useProgram(meshProg.p);
    gl.uniformMatrix4fv(meshProg.u.uMVP, false, mvp);
    gl.uniformMatrix4fv(meshProg.u.uMV, false, mv);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, tex.tex);
    gl.uniform1i(meshProg.u.uParts, 0);
    gl.uniform1i(meshProg.u.uPartsW, tex.w);
    gl.uniform1f(meshProg.u.uExplode, explode);
    gl.uniform1i(meshProg.u.uAxis, axis);
    gl.uniform1f(meshProg.u.uD, axis >= 0 ? clipD() : 0);
    gl.uniform1i(meshProg.u.uFlip, state.clipFlip ? 1 : 0);
    gl.uniform1i(meshProg.u.uEdges, state.edges ? 1 : 0);
    gl.uniform1i(meshProg.u.uPick, 0);
    gl.uniform1i(meshProg.u.uMode, 0);
  }
  function drawOverlays(mvp, mv) {
    var r = 0.014 * diag * state.guardSize, explode = state.explode;
    // Guards: dark outline (inverted hull), then the white sphere; translucent where hidden.
    if (state.guards && guardBuf) {
      gl.useProgram(sphereProg.p);
      gl.uniformMatrix4fv(sphereProg.u.uMVP, false, mvp);
      gl.uniformMatrix4fv(sphereProg.u.uMV, false, mv);
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, partTex.tex);
      gl.uniform1i(sphereProg.u.uParts, 0);
      gl.uniform1i(sphereProg.u.uPartsW, partTex.w);
      gl.uniform1f(sphereProg.u.uExplode, explode);
      var la = sphereProg.a('aPos'), lc = sphereProg.a('aCenter'), lq = sphereProg.a('aPart');
      gl.bindBuffer(gl.ARRAY_BUFFER, sphereBuf);
      gl.enableVertexAttribArray(la); gl.vertexAttribPointer(la, 3, gl.FLOAT, false, 12, 0); gl.vertexAttribDivisor(la, 0);
      gl.bindBuffer(gl.ARRAY_BUFFER, guardBuf);
      gl.enableVertexAttribArray(lc); gl.vertexAttribPointer(lc, 3, gl.FLOAT, false, 16, 0); gl.vertexAttribDivisor(lc, 1);
      gl.enableVertexAttribArray(lq); gl.vertexAttribPointer(lq, 1, gl.FLOAT, false, 16, 12); gl.vertexAttribDivisor(lq, 1);
      var n = sphere.length / 3, gc = D.colors.guard, go = D.colors.outline;
      // Hidden parts first (translucent, no depth writes), then the visible parts on top.
      [[gl.GREATER, D.hidden_guard_alpha, false], [gl.LEQUAL, 1.0, true]].forEach(function (pass) {
        gl.depthFunc(pass[0]);
        gl.depthMask(pass[2]);
        if (pass[1] < 1) { gl.enable(gl.BLEND); gl.blendFuncSeparate(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA); }
        gl.cullFace(gl.FRONT);
        gl.uniform1f(sphereProg.u.uRadius, r * 1.22);
        gl.uniform4f(sphereProg.u.uColor, go[0] / 255, go[1] / 255, go[2] / 255, pass[1]);
        gl.uniform1i(sphereProg.u.uFlat, 1);
        gl.drawArraysInstanced(gl.TRIANGLES, 0, n, nGuards);
        gl.cullFace(gl.BACK);
        gl.uniform1f(sphereProg.u.uRadius, r);
        gl.uniform4f(sphereProg.u.uColor, gc[0] / 255, gc[1] / 255, gc[2] / 255, pass[1]);
        gl.uniform1i(sphereProg.u.uFlat, 0);
        gl.drawArraysInstanced(gl.TRIANGLES, 0, n, nGuards);
        gl.disable(gl.BLEND);
      });
      gl.vertexAttribDivisor(lc, 0); gl.vertexAttribDivisor(lq, 0);
      gl.disableVertexAttribArray(lc); gl.disableVertexAttribArray(lq);
      gl.depthFunc(gl.LEQUAL); gl.depthMask(true);
    }
    // Skeleton lines and candidate points: solid where visible, faint where hidden.
    var items = [];
    if (state.skeleton && skel && state.explode === 0) items.push([skel, gl.LINES, D.colors.skeleton, 1]);
    if (state.candidates && cand && state.explode === 0) items.push([cand, gl.POINTS, D.colors.candidate, 4]);
    if (items.length) {
      gl.useProgram(lineProg.p);
      gl.uniformMatrix4fv(lineProg.u.uMVP, false, mvp);
      var lp = lineProg.a('aPos');
      items.forEach(function (it) {
        gl.bindBuffer(gl.ARRAY_BUFFER, it[0].buf);
        gl.enableVertexAttribArray(lp); gl.vertexAttribPointer(lp, 3, gl.FLOAT, false, 12, 0);
        gl.uniform1f(lineProg.u.uSize, it[3] * (window.devicePixelRatio || 1));
        var c = it[2];
        [[gl.LEQUAL, 1.0], [gl.GREATER, 0.35]].forEach(function (pass) {
          gl.depthFunc(pass[0]);
          gl.depthMask(pass[1] === 1);
          gl.enable(gl.BLEND); gl.blendFuncSeparate(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
          gl.uniform4f(lineProg.u.uColor, c[0] / 255, c[1] / 255, c[2] / 255, pass[1]);
          gl.drawArrays(it[1], 0, it[0].count);
        });
        gl.disable(gl.BLEND);
      });
      gl.depthFunc(gl.LEQUAL); gl.depthMask(true);
    }
  }
  function mainMatrices(w, h) {
    var cam = state.cam, aspect = w / h;
    var near = Math.max(cam.dist * 0.01, cam.dist - 2 * diag), far = cam.dist + 2 * diag * (1 + state.explode);
    var mv = viewMatrix(cam);
    return { mv: mv, mvp: mul(perspective(aspect, near, far), mv) };
  }
  function insetRect(w, h) {
    var s = Math.round(Math.min(0.38 * w, 0.48 * h));
    var m = Math.round(12 * (window.devicePixelRatio || 1));
    return [w - s - m, m, s, s];
  }
  function render() {
    dirty = false;
    var dpr = window.devicePixelRatio || 1;
    var w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    if (!state.cam.dist) state.cam.dist = fitDistance(state.cam, fitPoints(), state.cam.target, w / h);
    updateGeometry();
    gl.viewport(0, 0, w, h);
    gl.disable(gl.SCISSOR_TEST);
    gl.clearColor(0, 0, 0, 0);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST); gl.depthFunc(gl.LEQUAL);
    gl.enable(gl.CULL_FACE); gl.cullFace(gl.BACK);
    var M = mainMatrices(w, h);
    setMeshUniforms(M.mvp, M.mv, partTex, state.explode, state.clipAxis);
    var drawn = drawBatch(mainA);
    if (interfacesBuilt && needInterfaces()) drawn += drawBatch(mainB);
    if (state.clipAxis >= 0) {
      gl.uniform1i(meshProg.u.uAxis, -1);
      drawn += drawBatch(mainC);
    }
    drawOverlays(M.mvp, M.mv);
    setStatus('drawn-triangles', drawn);
    // Ball inset.
    if (ball) {
      var R = insetRect(w, h);
      var inset = $('inset');
      inset.style.width = R[2] / dpr + 'px'; inset.style.height = R[3] / dpr + 'px';
      gl.viewport(R[0], R[1], R[2], R[3]);
      gl.enable(gl.SCISSOR_TEST); gl.scissor(R[0], R[1], R[2], R[3]);
      gl.clearColor(0.09, 0.10, 0.12, 1.0);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      var bc = { az: state.cam.az, el: state.cam.el, up: state.cam.up, target: [0, 0, 0], dist: 0 };
      bc.dist = fitDistance(bc, BALL_FIT, bc.target, 1);
      var bmv = viewMatrix(bc), bmvp = mul(perspective(1, bc.dist * 0.05, bc.dist + 4), bmv);
      setMeshUniforms(bmvp, bmv, ball.tex, 0, state.clipAxis);
      gl.uniform1i(meshProg.u.uMode, 1);
      var bd = drawBatch(ball.A);
      if (state.clipAxis >= 0) { gl.uniform1i(meshProg.u.uAxis, -1); bd += drawBatch(ball.C); }
      if (ball.bad.count) {
        gl.disable(gl.CULL_FACE);
        gl.uniform1i(meshProg.u.uAxis, -1);
        gl.uniform1i(meshProg.u.uMode, 2);
        var ic = D.colors.inverted;
        gl.uniform3f(meshProg.u.uTint, ic[0] / 255, ic[1] / 255, ic[2] / 255);
        gl.depthFunc(gl.ALWAYS);
        drawBatch(ball.bad);
        gl.depthFunc(gl.LEQUAL);
        gl.enable(gl.CULL_FACE);
      }
      setStatus('ball-drawn-triangles', bd);
      setStatus('ball-cut-faces', ball.C.count);
      gl.disable(gl.SCISSOR_TEST);
    }
    frames++;
    setStatus('frames', frames);
  }
  function redraw() {
    if (dirty) return;
    dirty = true;
    requestAnimationFrame(function () { try { render(); } catch (e) { fail('Viewer error: ' + e.message); } });
  }

  // Part under a pixel (id buffer).
  var pickFbo = null, pickTex = null, pickDepth = null, pickSize = [0, 0];
  function pick(cx, cy) {
    var w = canvas.width, h = canvas.height;
    if (!pickFbo || pickSize[0] !== w || pickSize[1] !== h) {
      pickFbo = pickFbo || gl.createFramebuffer();
      pickTex = pickTex || gl.createTexture();
      pickDepth = pickDepth || gl.createRenderbuffer();
      gl.bindTexture(gl.TEXTURE_2D, pickTex);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA8, w, h, 0, gl.RGBA, gl.UNSIGNED_BYTE, null);
      gl.bindRenderbuffer(gl.RENDERBUFFER, pickDepth);
      gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT24, w, h);
      gl.bindFramebuffer(gl.FRAMEBUFFER, pickFbo);
      gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, pickTex, 0);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, pickDepth);
      pickSize = [w, h];
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, pickFbo);
    gl.viewport(0, 0, w, h);
    gl.clearColor(0, 0, 0, 0);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    var M = mainMatrices(w, h);
    setMeshUniforms(M.mvp, M.mv, partTex, state.explode, state.clipAxis);
    gl.uniform1i(meshProg.u.uPick, 1);
    drawBatch(mainA);
    if (interfacesBuilt && needInterfaces()) drawBatch(mainB);
    if (state.clipAxis >= 0) { gl.uniform1i(meshProg.u.uAxis, -1); drawBatch(mainC); }
    var px = new Uint8Array(4);
    gl.readPixels(Math.round(cx), Math.round(h - 1 - cy), 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    var id = px[0] + 256 * px[1] + 65536 * px[2];
    return id - 1;
  }

  function select(p) {
    state.selected = p;
    selectBall(p);
    var note = $('ball-note');
    if (p >= 0 && D.balls) {
      var i = ballIndex(p);
      note.textContent = i >= 0 ? 'Part ' + p + ' on the unit ball, sliced by the same clipping plane (the image of the kept tets); stripes are levels of the radius.'
        : 'Part ' + p + ' has no ball map.';
    }
    syncPanel(); writeHash(); redraw();
  }

  // ---------------------------------------------------------------- input
  var pointers = {}, drag = null;
  function pointerList() { return Object.keys(pointers).map(function (k) { return pointers[k]; }); }
  canvas.addEventListener('contextmenu', function (e) { e.preventDefault(); });
  canvas.addEventListener('pointerdown', function (e) {
    canvas.setPointerCapture(e.pointerId);
    pointers[e.pointerId] = { x: e.clientX, y: e.clientY };
    drag = { x: e.clientX, y: e.clientY, moved: 0, pan: e.button === 2 || e.button === 1 || e.shiftKey };
  });
  canvas.addEventListener('pointermove', function (e) {
    var p = pointers[e.pointerId];
    if (!p || !drag) return;
    var list = pointerList(), dx = e.clientX - p.x, dy = e.clientY - p.y;
    var cam = state.cam, fr = frame(cam), scale = 2 * cam.dist * Math.tan(FOV_Y / 2) / canvas.clientHeight;
    if (list.length >= 2) {
      cam.auto = false;
      var o = list[0] === p ? list[1] : list[0];
      var d0 = Math.hypot(p.x - o.x, p.y - o.y), d1 = Math.hypot(e.clientX - o.x, e.clientY - o.y);
      if (d0 > 0 && d1 > 0) cam.dist *= d0 / d1;
      dx /= 2; dy /= 2;
      for (var k = 0; k < 3; k++) cam.target[k] += scale * (-dx * fr.right[k] + dy * fr.up[k]);
    } else if (drag.pan) {
      cam.auto = false;
      for (var j = 0; j < 3; j++) cam.target[j] += scale * (-dx * fr.right[j] + dy * fr.up[j]);
    } else {
      cam.az -= dx * 0.4;
      cam.el = Math.max(-89, Math.min(89, cam.el + dy * 0.4));
    }
    drag.moved += Math.abs(dx) + Math.abs(dy);
    p.x = e.clientX; p.y = e.clientY;
    redraw();
  });
  function endPointer(e) {
    var wasClick = drag && drag.moved < 4 && pointerList().length === 1;
    delete pointers[e.pointerId];
    if (wasClick && e.type === 'pointerup') {
      var r = canvas.getBoundingClientRect(), dpr = window.devicePixelRatio || 1;
      var p = pick((e.clientX - r.left) * dpr, (e.clientY - r.top) * dpr);
      if (p >= 0 && p < nParts) select(p);
      redraw();
    }
    if (!pointerList().length) drag = null;
  }
  canvas.addEventListener('pointerup', endPointer);
  canvas.addEventListener('pointercancel', endPointer);
  canvas.addEventListener('wheel', function (e) {
    e.preventDefault();
    state.cam.auto = false;
    state.cam.dist *= Math.exp(Math.max(-1, Math.min(1, e.deltaY * (e.deltaMode === 1 ? 0.05 : 0.0015))));
    redraw();
  }, { passive: false });
  function resetView() {
    state.cam.az = D.view.azimuth_deg; state.cam.el = D.view.elevation_deg;
    state.cam.target = centre.slice(); state.cam.dist = 0; state.cam.auto = true;
    redraw();
  }
  canvas.addEventListener('dblclick', resetView);
  $('reset').addEventListener('click', resetView);
  // Until the user zooms or pans, the view stays fitted to the window.
  window.addEventListener('resize', function () { if (state.cam.auto) state.cam.dist = 0; redraw(); });

  function onInput(id, f) { $(id).addEventListener('input', function (e) { f(e.target); writeHash(); redraw(); }); }
  onInput('explode', function (el) {
    state.explode = +el.value; $('explode-out').textContent = state.explode.toFixed(2);
    if (state.cam.auto) state.cam.dist = 0;
    updateParts();
  });
  onInput('show-guards', function (el) { state.guards = el.checked; });
  onInput('guard-size', function (el) { state.guardSize = +el.value; });
  onInput('show-skeleton', function (el) { state.skeleton = el.checked; });
  onInput('show-candidates', function (el) { state.candidates = el.checked; });
  onInput('show-edges', function (el) { state.edges = el.checked; });
  onInput('up', function (el) { state.cam.up = el.value; state.cam.dist = 0; });
  onInput('clip-axis', function (el) { state.clipAxis = 'xyz'.indexOf(el.value); });
  onInput('clip-offset', function (el) { state.clipT = +el.value; $('clip-out').textContent = state.clipT.toFixed(3); });
  onInput('clip-flip', function (el) { state.clipFlip = el.checked; });
  var bp = $('ball-part');
  if (bp) bp.addEventListener('change', function () { select(+bp.value); });
  legendItems.forEach(function (li) {
    var p = +li.getAttribute('data-part'), cb = li.querySelector('input');
    if (cb) cb.addEventListener('change', function () { state.hidden[p] = cb.checked ? 0 : 1; updateParts(); writeHash(); redraw(); });
    li.addEventListener('click', function (e) { if (e.target !== cb) select(state.selected === p ? -1 : p); });
  });
  function setAll(hidden) { for (var p = 0; p < nParts; p++) state.hidden[p] = hidden; updateParts(); syncPanel(); writeHash(); redraw(); }
  $('all').addEventListener('click', function () { setAll(0); });
  $('none').addEventListener('click', function () { setAll(1); });

  // ---------------------------------------------------------------- start
  updateParts();
  if (state.selected >= 0) select(state.selected);
  syncPanel();
  setStatus('boundary-triangles', mainA.count);
  setStatus('parts', nParts);
  render();
  // #pick=fx,fy: report the part under that point of the canvas (fractions of its size).
  if (state.pickAt && state.pickAt.length === 2 && isFinite(state.pickAt[0]) && isFinite(state.pickAt[1])) {
    setStatus('picked', pick(state.pickAt[0] * canvas.width, state.pickAt[1] * canvas.height));
  }
  setStatus('init-ms', Math.round(performance.now() - t0));
  if (statusEl.getAttribute('data-state') !== 'error') setStatus('state', 'ok');
})();
