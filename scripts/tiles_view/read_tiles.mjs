// Reads a Sylva tileset with loaders.gl (@loaders.gl/3d-tiles 4.3.4), as a 3D Tiles client
// does: the tileset JSON, then every tile's content (GLB with external buffers and images),
// served over HTTP from the tileset's folder. Prints what it read as JSON.
//   node read_tiles.mjs NPM_PREFIX DIR/tileset.json
// (NPM_PREFIX: a folder where `npm install @loaders.gl/core@4.3.4 @loaders.gl/3d-tiles@4.3.4` ran.)
import http from "node:http";
import { pathToFileURL } from "node:url";
import fs from "node:fs";
import path from "node:path";

const [prefix, tilesetFile] = process.argv.slice(2);
const entry = (p) => pathToFileURL(path.join(prefix, "node_modules", p, "dist/index.js")).href;
const { load } = await import(entry("@loaders.gl/core"));
const { Tiles3DLoader } = await import(entry("@loaders.gl/3d-tiles"));

// Served over HTTP from the tileset's folder, as a viewer reads it (and nothing outside it).
const dir = path.dirname(path.resolve(tilesetFile));
const server = http.createServer((req, res) => {
  const name = path.basename(decodeURIComponent(new URL(req.url, "http://x").pathname));
  fs.readFile(path.join(dir, name), (err, data) => {
    if (err) { res.writeHead(404); res.end(); } else { res.writeHead(200); res.end(data); }
  });
});
await new Promise((ok) => server.listen(0, "127.0.0.1", ok));
const base = `http://127.0.0.1:${server.address().port}/`;
const tileset = await load(base + path.basename(tilesetFile), Tiles3DLoader);
const out = { version: tileset.asset?.version, tiles: 0, instances: 0, points: 0, nodes: 0, transform: tileset.root.transform ?? null };
async function walk(t) {
  if (t.contentUrl) {
    const c = await load(t.contentUrl, Tiles3DLoader, { "3d-tiles": { loadGLTF: true }, gltf: { loadImages: false } });
    out.tiles++;
    const g = c.gltf;
    // loaders.gl resolves accessor indices into accessor objects.
    const count = (a) => (typeof a === "number" ? g.accessors[a] : a).count;
    for (const n of g.nodes || []) {
      out.nodes++;
      const inst = n.extensions?.EXT_mesh_gpu_instancing;
      if (inst) out.instances += count(inst.attributes.TRANSLATION);
    }
    for (const m of g.meshes || []) for (const p of m.primitives) if (p.mode === 0) out.points += count(p.attributes.POSITION);
  }
  for (const c of t.children || []) await walk(c);
}
await walk(tileset.root);
console.log(JSON.stringify(out));
server.close();
