// Starts a real orbitlab-server on 127.0.0.1 with ephemeral ports and a fresh data directory,
// and waits for DATA_DIR/ports.json. Shared by the Node-based tests.
import { spawn } from 'node:child_process';
import { mkdtempSync, readFileSync, existsSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

// `dataDir`: start on a prepared directory (a store to open) instead of a fresh one; it is
// removed on stop all the same.
export async function startServer({ binary = process.env.ORBITLAB_SERVER, args = [], dataDir } = {}) {
  if (!binary) throw new Error('ORBITLAB_SERVER must name the orbitlab-server binary');
  dataDir ??= mkdtempSync(join(tmpdir(), 'orbitlab-e2e-'));
  const child = spawn(binary, ['--http-listen', '127.0.0.1:0', '--grpc-listen', '127.0.0.1:0',
    '--data-dir', dataDir, ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  child.stdout.on('data', (d) => { log += d; });
  child.stderr.on('data', (d) => { log += d; });
  const portsFile = join(dataDir, 'ports.json');
  const deadline = Date.now() + 15000;
  while (!existsSync(portsFile)) {
    if (child.exitCode !== null) throw new Error(`server exited early:\n${log}`);
    if (Date.now() > deadline) throw new Error(`server did not start:\n${log}`);
    await new Promise((r) => setTimeout(r, 50));
  }
  const ports = JSON.parse(readFileSync(portsFile, 'utf8'));
  return {
    ports,
    url: `http://127.0.0.1:${ports.http}`,
    log: () => log,
    async stop() {
      if (child.exitCode === null) {
        const exited = new Promise((r) => child.once('exit', r));
        child.kill('SIGTERM');
        await exited;
      }
      rmSync(dataDir, { recursive: true, force: true });
    },
  };
}
