// Types of web/src/three/index.js: the three.js plugin and loader for pdeanim.
import { AnimationClip, Loader, LoadingManager, Material, Mesh, NumberKeyframeTrack, Object3D, Scene } from 'three';
import type { GLTF, GLTFLoaderPlugin, GLTFParser } from 'three/examples/jsm/loaders/GLTFLoader.js';
import type { PdeanimDecoder, PdeanimRuntime } from '../pdeanim.js';

export declare const EXTENSION_NAME: 'PDEANIM_mesh_animation';

export declare class PdeanimPlayer {
  constructor(decoder: PdeanimDecoder, mesh: Mesh, options?: { normals?: boolean });
  readonly decoder: PdeanimDecoder;
  readonly mesh: Mesh;
  /** The time of the pose shown (NaN before the first update). */
  readonly time: number;
  readonly timeStart: number;
  readonly timeEnd: number;
  readonly duration: number;
  /** Shows the pose at t seconds. */
  update(t: number): void;
  /** Shows the pose at the mesh's `pdeanimTime` (what an AnimationMixer clip sets). */
  sync(): void;
  /** A track on the mesh's `pdeanimTime`: identity over the file's range. */
  track(): NumberKeyframeTrack;
  clip(name?: string): AnimationClip;
  dispose(): void;
}

export declare function syncPdeanim(root: Object3D): void;
export declare function autoSync(scene: Scene): void;

export interface PdeanimPluginOptions {
  runtime?: PdeanimRuntime | Promise<PdeanimRuntime>;
  normals?: boolean;
  /** runtime.open's decodeAll (default true): every segment decoded at load. */
  decodeAll?: boolean;
}

export declare class PdeanimGLTFPlugin implements GLTFLoaderPlugin {
  constructor(parser: GLTFParser, options?: PdeanimPluginOptions);
  readonly name: 'PDEANIM_mesh_animation';
  afterRoot(gltf: GLTF): Promise<void>;
}

export interface PdeanimLoadResult { mesh: Mesh; player: PdeanimPlayer; clip: AnimationClip; }

export declare class PdeanimLoader extends Loader<PdeanimLoadResult> {
  constructor(manager?: LoadingManager, options?: PdeanimPluginOptions & { material?: Material });
  parse(buffer: ArrayBuffer | Uint8Array): Promise<PdeanimLoadResult>;
}
