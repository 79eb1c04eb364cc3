// Plays a glTF export (spec §12) in three.js, headless in Node: GLTFLoader reads the file (it
// keeps JOINTS_0/WEIGHTS_0 only and renormalises them), an AnimationMixer poses the scene at the
// key times of the given motion frames, and SkinnedMesh.getVertexPosition gives each vertex
// where three.js draws it (its CPU form of the skinning shader).
//
//     node scripts/three_pose.mjs FILE.glb OUT.bin FRAME[,FRAME...]|all
//
// OUT.bin: for each frame in the order given (`all`: every key), every vertex's x y z as
// little-endian f32, in world coordinates (the mesh node's transform applied). Prints one JSON
// line: the vertex count, the frames written, the keys of the animation, and whether the file
// has a second set of joints (which three.js does not read).
import { readFileSync, writeFileSync } from "node:fs";
import { AnimationMixer, LoopOnce, Vector3 } from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";

const [file, out, frameList] = process.argv.slice(2);
if (!file || !out || !frameList) {
  console.error("usage: node scripts/three_pose.mjs FILE.glb OUT.bin FRAME[,FRAME...]|all");
  process.exit(2);
}
const requested = frameList === "all" ? null : frameList.split(",").map((f) => Number.parseInt(f, 10));
if (!file.endsWith(".glb")) {
  console.error(`${file}: a .glb (a .gltf's .bin would be fetched, which Node's loader cannot)`);
  process.exit(2);
}
const buffer = withoutTextures(readFileSync(file));

// Node has no image decoder for GLTFLoader's textures: the images, textures and the
// materials' texture slots are taken out of the JSON chunk before loading (the geometry, the
// skin and the animation, which this script plays, are untouched).
function withoutTextures(bytes) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const jsonLength = view.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength)));
  if (!json.images && !json.textures) {
    return bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  }
  delete json.images;
  delete json.textures;
  delete json.samplers;
  for (const m of json.materials ?? []) {
    for (const key of ["normalTexture", "occlusionTexture", "emissiveTexture"]) delete m[key];
    if (m.pbrMetallicRoughness) {
      delete m.pbrMetallicRoughness.baseColorTexture;
      delete m.pbrMetallicRoughness.metallicRoughnessTexture;
    }
  }
  let text = JSON.stringify(json);
  while (text.length % 4 !== 0) text += " ";
  const jsonBytes = new TextEncoder().encode(text);
  const rest = bytes.subarray(20 + jsonLength);
  const out = new Uint8Array(20 + jsonBytes.length + rest.length);
  const outView = new DataView(out.buffer);
  out.set(bytes.subarray(0, 20));
  outView.setUint32(8, out.length, true);
  outView.setUint32(12, jsonBytes.length, true);
  out.set(jsonBytes, 20);
  out.set(rest, 20 + jsonBytes.length);
  return out.buffer;
}

const gltf = await new Promise((resolve, reject) =>
  new GLTFLoader().parse(buffer, "", resolve, reject),
);
// One skinned mesh a primitive (three.js makes a group of them for a mesh of several), in
// the primitives' order: their vertices one after another are the file's.
const meshes = [];
gltf.scene.traverse((o) => {
  if (o.isSkinnedMesh) meshes.push(o);
});
if (meshes.length !== gltf.parser.json.meshes[0].primitives.length) {
  console.error(`${file}: expected a skinned mesh a primitive, found ${meshes.length}`);
  process.exit(1);
}
const clip = gltf.animations[0];
if (!clip) {
  console.error(`${file}: no animation`);
  process.exit(1);
}
// The keys of every track are the motion's frames, k × Frame Time.
const times = clip.tracks.reduce((a, t) => (t.times.length > a.length ? t.times : a), []);
// Played once and held at its end, so that the last key is the last frame (a repeating action
// would wrap the clip's duration to time 0); reset before each frame, as setTime leaves a held
// action where it stopped.
const frames = requested ?? Array.from(times, (_, k) => k);
const mixer = new AnimationMixer(gltf.scene);
const action = mixer.clipAction(clip);
action.setLoop(LoopOnce, 1);
action.clampWhenFinished = true;

const count = meshes.reduce((n, m) => n + m.geometry.attributes.position.count, 0);
const result = new Float32Array(frames.length * count * 3);
const p = new Vector3();
frames.forEach((frame, f) => {
  if (!(frame >= 0 && frame < times.length)) {
    console.error(`${file}: frame ${frame} is not a key (0 to ${times.length - 1})`);
    process.exit(1);
  }
  action.reset().play();
  mixer.setTime(times[frame]);
  gltf.scene.updateMatrixWorld(true);
  let i = 0;
  for (const mesh of meshes) {
    for (let k = 0; k < mesh.geometry.attributes.position.count; k++, i++) {
      mesh.getVertexPosition(k, p);
      p.applyMatrix4(mesh.matrixWorld);
      result.set([p.x, p.y, p.z], (f * count + i) * 3);
    }
  }
});
writeFileSync(out, new Uint8Array(result.buffer));
const second = gltf.parser.json.meshes[0].primitives[0].attributes.JOINTS_1 !== undefined;
console.log(
  JSON.stringify({
    vertices: count,
    frames: frames.length,
    keys: times.length,
    second_set: second,
  }),
);
