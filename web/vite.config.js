// Builds the dashboard into web/dist/ with relative asset paths: the daemon serves
// WEB_DIR/index.html at / (and /web/) and WEB_DIR/{path} at /{path} and /web/{path}
// (server/API.md), so the page works at either place. The studies/*.json specs of the repository are copied into
// dist/studies/ with an index.json, so the submit form can offer them.
import { defineConfig } from 'vite';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const studiesDir = path.resolve(here, '../studies');

// The ready specs: every studies/*.json that parses as a JSON object and is not a schema.
function readSpecs() {
  if (!fs.existsSync(studiesDir)) return [];
  const out = [];
  for (const file of fs.readdirSync(studiesDir).sort()) {
    if (!file.endsWith('.json') || file.endsWith('.schema.json')) continue;
    const text = fs.readFileSync(path.join(studiesDir, file), 'utf8');
    let j;
    try { j = JSON.parse(text); } catch { continue; }
    if (!j || typeof j !== 'object' || Array.isArray(j) || '$schema' in j) continue;
    out.push({ file, text, name: String(j.name ?? file), description: String(j.description ?? '') });
  }
  return out;
}

function studiesPlugin() {
  return {
    name: 'wetsweep-studies',
    generateBundle() {
      const specs = readSpecs();
      for (const s of specs) this.emitFile({ type: 'asset', fileName: `studies/${s.file}`, source: s.text });
      const index = specs.map(({ file, name, description }) => ({ file, name, description }));
      this.emitFile({ type: 'asset', fileName: 'studies/index.json', source: JSON.stringify(index, null, 1) + '\n' });
    },
  };
}

export default defineConfig({
  base: './',
  plugins: [studiesPlugin()],
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    target: 'es2020',
    chunkSizeWarningLimit: 200,
  },
});
