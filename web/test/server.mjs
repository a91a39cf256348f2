// A static HTTP server for the browser tests, the benchmark and the demo: serves the
// repository root at / and, optionally, one more folder at /work/ (files the tests make).
// Usage as a program: node web/test/server.mjs [PORT]   (serves the repository on localhost).
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const MIME = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.mjs': 'text/javascript; charset=utf-8',
  '.json': 'application/json', '.wasm': 'application/wasm', '.css': 'text/css', '.png': 'image/png',
  '.glb': 'model/gltf-binary', '.gltf': 'model/gltf+json', '.svg': 'image/svg+xml',
};

export const REPO_ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');

// Resolves a URL path under `root`, refusing anything outside it.
function under(root, rel) {
  const p = path.resolve(root, '.' + path.sep + decodeURIComponent(rel));
  return p === root || p.startsWith(root + path.sep) ? p : null;
}

// `dist` (optional) replaces web/dist/: a variant build of the module (web/build.sh).
export function serve({ port = 0, root = REPO_ROOT, work = null, dist = null } = {}) {
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://localhost');
    let file = null;
    if (work && url.pathname.startsWith('/work/')) file = under(path.resolve(work), url.pathname.slice(6));
    else if (dist && url.pathname.startsWith('/web/dist/')) file = under(path.resolve(dist), url.pathname.slice(10));
    else file = under(path.resolve(root), url.pathname.slice(1));
    if (file && fs.existsSync(file) && fs.statSync(file).isDirectory()) file = path.join(file, 'index.html');
    if (!file || !fs.existsSync(file)) {
      res.writeHead(404);
      res.end('not found');
      return;
    }
    res.writeHead(200, {
      'Content-Type': MIME[path.extname(file)] || 'application/octet-stream',
      'Cache-Control': 'no-store',
    });
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((resolve) => server.listen(port, '127.0.0.1', () => resolve(server)));
}

if (process.argv[1] && fileURLToPath(import.meta.url) === path.resolve(process.argv[1])) {
  const port = Number(process.argv[2] || 8080);
  serve({ port }).then(() => console.log(`serving ${REPO_ROOT} at http://127.0.0.1:${port}/ (demo: /web/demo/)`));
}
