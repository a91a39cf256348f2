// three.js integration of the pdeanim runtime: a GLTFLoader plugin that plays the
// PDEANIM_mesh_animation extension (spec/gltf/PDEANIM_mesh_animation/README.md) and a
// loader for plain .pdeanim files. Both give PdeanimPlayers: each owns a decoder and
// rewrites its mesh's position (and normal) attribute from evaluate(t).
//
// Timing: a player shows the pose at t after update(t), or, driven by an AnimationMixer,
// at the clip's time: the clip gets a NumberKeyframeTrack on the mesh's `pdeanimTime`
// property (identity over the file's range, LINEAR, so any t between frames), and
// sync() (or syncPdeanim(root), or autoSync(scene) once) evaluates at that time. sync
// runs before three uploads the geometry: a player cannot hook the upload itself (three
// uploads attributes while projecting, before any object's onBeforeRender).
import {
  AnimationClip, BufferAttribute, BufferGeometry, DoubleSide, DynamicDrawUsage, FileLoader, InterpolateLinear, Loader,
  Mesh, MeshStandardMaterial, NumberKeyframeTrack,
} from 'three';
import { loadPdeanim } from '../pdeanim.js';

export const EXTENSION_NAME = 'PDEANIM_mesh_animation';

/** Plays one .pdeanim decoder on one mesh. */
export class PdeanimPlayer {
  constructor(decoder, mesh, { normals = true } = {}) {
    this.decoder = decoder;
    this.mesh = mesh;
    this.time = NaN;
    const n = 3 * decoder.vertexCount;
    const geometry = mesh.geometry;
    // Fresh arrays: the loaded attributes may view a shared glTF buffer.
    this.positions = new BufferAttribute(new Float32Array(n), 3).setUsage(DynamicDrawUsage);
    geometry.setAttribute('position', this.positions);
    this.normals = null;
    if (normals) {
      this.normals = new BufferAttribute(new Float32Array(n), 3).setUsage(DynamicDrawUsage);
      geometry.setAttribute('normal', this.normals);
    }
    // The pose moves beyond the first frame's bounds: a sphere over the whole clip would
    // need every frame, so the mesh is never culled and its sphere follows each pose.
    mesh.frustumCulled = false;
    mesh.pdeanimTime = decoder.timeStart;
    mesh.userData.pdeanim = this;
    this.update(decoder.timeStart);
  }

  get timeStart() { return this.decoder.timeStart; }
  get timeEnd() { return this.decoder.timeEnd; }
  get duration() { return this.decoder.timeEnd - this.decoder.timeStart; }

  /** Shows the pose at t seconds (any t; clamped to the file's range, or looped). */
  update(t) {
    if (t === this.time) return;
    this.decoder.evaluate(t, this.positions.array, this.normals ? this.normals.array : undefined);
    this.positions.needsUpdate = true;
    if (this.normals) this.normals.needsUpdate = true;
    this.mesh.geometry.boundingSphere = null;
    this.mesh.geometry.boundingBox = null;
    this.time = t;
  }

  /** Shows the pose at the time an AnimationMixer gave the mesh (its `pdeanimTime`). */
  sync() { this.update(this.mesh.pdeanimTime); }

  /** The track that makes a clip drive this player (identity time over the file's range). */
  track() {
    const t0 = this.decoder.timeStart, t1 = Math.max(this.decoder.timeEnd, t0);
    return new NumberKeyframeTrack(`${this.mesh.uuid}.pdeanimTime`, [t0, t1], [t0, t1], InterpolateLinear);
  }

  /** An AnimationClip that plays the file alone. */
  clip(name = 'pdeanim') { return new AnimationClip(name, -1, [this.track()]); }

  dispose() {
    this.decoder.close();
    delete this.mesh.userData.pdeanim;
  }
}

/** Calls sync() on every player under `root`. */
export function syncPdeanim(root) {
  root.traverse((o) => { if (o.userData && o.userData.pdeanim) o.userData.pdeanim.sync(); });
}

/** Syncs every player under `scene` before each render (chains scene.onBeforeRender). */
export function autoSync(scene) {
  const before = scene.onBeforeRender;
  scene.onBeforeRender = function (...a) {
    syncPdeanim(scene);
    return before.apply(this, a);
  };
}

/**
 * The GLTFLoader plugin: `loader.register((parser) => new PdeanimGLTFPlugin(parser, options))`.
 * options.runtime: a PdeanimRuntime (or its promise; default loadPdeanim()); options.normals
 * (default true): also rewrite NORMAL; options.decodeAll (default true): runtime.open's
 * option, every segment decoded at load, because playback then decodes no segment for a
 * little more memory (web/README.md, "three.js"). After loading,
 * gltf.userData.pdeanimPlayers lists the players, and each clip of an animation with the
 * extension drives its nodes' players.
 * Fallback morph targets are dropped (spec rule 5). A file the runtime refuses leaves the
 * primitive as glTF gave it and is listed in gltf.userData.pdeanimErrors.
 */
export class PdeanimGLTFPlugin {
  constructor(parser, options = {}) {
    this.parser = parser;
    this.name = EXTENSION_NAME;
    this.options = options;
  }

  async afterRoot(gltf) {
    const parser = this.parser, json = parser.json;
    gltf.userData.pdeanimPlayers = [];
    gltf.userData.pdeanimErrors = [];
    if (!(json.extensionsUsed || []).includes(EXTENSION_NAME)) return;
    const runtime = await (this.options.runtime || loadPdeanim());
    const byMesh = new Map();  // mesh index -> players
    const meshes = [];
    gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
    for (const object of meshes) {
      const assoc = parser.associations.get(object);
      if (!assoc || assoc.meshes === undefined) continue;
      const def = json.meshes[assoc.meshes].primitives[assoc.primitives || 0];
      const ext = def && def.extensions && def.extensions[EXTENSION_NAME];
      if (!ext) continue;
      try {
        const view = await parser.getDependency('bufferView', ext.bufferView);
        const decoder = runtime.open(new Uint8Array(view), { decodeAll: this.options.decodeAll !== false });
        if (decoder.vertexCount !== object.geometry.getAttribute('position').count) {
          decoder.close();
          throw new Error(`${EXTENSION_NAME}: the file has another vertex count than POSITION`);
        }
        // Rule 5: the fallback morph targets are not applied while the file plays.
        object.geometry.morphAttributes = {};
        object.morphTargetInfluences = undefined;
        object.morphTargetDictionary = undefined;
        const player = new PdeanimPlayer(decoder, object, { normals: this.options.normals !== false && !!def.attributes.NORMAL });
        gltf.userData.pdeanimPlayers.push(player);
        if (!byMesh.has(assoc.meshes)) byMesh.set(assoc.meshes, []);
        byMesh.get(assoc.meshes).push(player);
      } catch (e) {
        gltf.userData.pdeanimErrors.push(e);
      }
    }
    // The animations that list nodes: their clips drive those nodes' players, and lose the
    // fallback's weights tracks for them.
    (json.animations || []).forEach((anim, i) => {
      const ext = anim.extensions && anim.extensions[EXTENSION_NAME];
      const clip = gltf.animations[i];
      if (!ext || !clip) return;
      for (const nodeIndex of ext.nodes || []) {
        const node = json.nodes[nodeIndex];
        if (!node || node.mesh === undefined) continue;
        for (const player of byMesh.get(node.mesh) || []) {
          clip.tracks = clip.tracks.filter((t) => !t.name.endsWith('.morphTargetInfluences'));
          clip.tracks.push(player.track());
        }
      }
      clip.resetDuration();
    });
  }
}

/**
 * Loads a plain .pdeanim file as a Mesh with a PdeanimPlayer:
 * `new PdeanimLoader().load(url, ({ mesh, player, clip }) => ...)` or `await loadAsync(url)`.
 * parse(bytes) does the same from bytes.
 */
export class PdeanimLoader extends Loader {
  constructor(manager, options = {}) {
    super(manager);
    this.options = options;
  }

  load(url, onLoad, onProgress, onError) {
    const loader = new FileLoader(this.manager);
    loader.setPath(this.path);
    loader.setResponseType('arraybuffer');
    loader.setRequestHeader(this.requestHeader);
    loader.setWithCredentials(this.withCredentials);
    loader.load(url, (buffer) => {
      this.parse(buffer).then(onLoad, (e) => {
        if (onError) onError(e); else console.error(e);
        this.manager.itemError(url);
      });
    }, onProgress, onError);
  }

  async parse(buffer) {
    const runtime = await (this.options.runtime || loadPdeanim());
    const decoder = runtime.open(buffer, { decodeAll: this.options.decodeAll !== false });
    const geometry = new BufferGeometry();
    geometry.setIndex(new BufferAttribute(decoder.triangles(), 1));
    const mesh = new Mesh(geometry, this.options.material || new MeshStandardMaterial({ color: 0xb0b8c8, side: DoubleSide }));
    mesh.name = 'pdeanim';
    const player = new PdeanimPlayer(decoder, mesh, { normals: this.options.normals !== false });
    return { mesh, player, clip: player.clip() };
  }
}
