// Drives a real cncjs server (installed by the test) through its own socket.io API: open the
// GRBL door's pseudo-terminal as a Grbl controller, load a G-code file, run it, and report
// what cncjs saw. Usage: node cncjs.js CNCJS_DIR PORT GCODE_FILE [hold | zero]
// `zero`: first jog to X10 Y20 and press "zero" as cncjs' buttons do (G10 L20 P1 X0 Y0 Z0),
// then run the job in work coordinates, then a parking macro (G53 G0 Z0).
// Prints one JSON line at the end: {"mpos": {...}, "activeState": ..., "sender": {...}, ...}.
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const { spawn } = require('child_process');

const [, , dir, port, file, mode] = process.argv;
const mod = (m) => require(path.join(dir, 'node_modules', m));
const jwt = mod('jsonwebtoken');
const io = mod('socket.io-client');

const secret = 'paw-door-test';
const rc = path.join(os.tmpdir(), `paw-cncrc-${process.pid}.json`);
fs.writeFileSync(rc, JSON.stringify({ secret, state: { checkForUpdates: false } }));
const httpPort = 20000 + (process.pid % 20000);
const bin = path.join(dir, 'node_modules', 'cncjs', 'bin', 'cncjs');
const verbose = process.env.PAW_DEBUG ? ['-vvv'] : [];
const server = spawn(process.execPath, [bin, '-H', '127.0.0.1', '-p', String(httpPort), '-c', rc, ...verbose], {
  stdio: ['ignore', 'pipe', 'pipe'],
});
let serverLog = '';
server.stdout.on('data', (d) => { serverLog += d; });
server.stderr.on('data', (d) => { serverLog += d; });

const log = [];
const fail = (why) => {
  console.log(JSON.stringify({ error: why, log: log.slice(-40), server: serverLog.slice(-2000) }));
  server.kill();
  process.exit(1);
};
setTimeout(() => fail("timed out"), Number(process.env.PAW_CNCJS_TIMEOUT_MS || 240000));

const gcode = fs.readFileSync(file, 'utf8');
let state = null;
let workflow = 'idle';
let sender = null; // the sender's status once it has sent and had answered every line
let started = false;
let running = false;
const holds = [];
let zeroPhase = 0; // zero mode: 1 zeroing sent, 2 zeroed, 3 parking sent
let zeroed = null;
let parked = null;
let jobEnd = null;

function connect(tries) {
  const token = jwt.sign({ id: '', name: 'paw-test' }, secret, { expiresIn: '1h' });
  const socket = io.connect(`http://127.0.0.1:${httpPort}`, {
    query: `token=${token}`,
    reconnection: false,
    transports: ['websocket'],
  });
  socket.on('connect_error', () => {
    socket.close();
    if (tries <= 0) fail('could not reach the cncjs server');
    setTimeout(() => connect(tries - 1), 250);
  });
  socket.on('connect', () => {
    // cncjs reports a state only when it changes: follow the job on a timer.
    setInterval(() => {
      if (!state || !state.status) return;
      if (mode === 'hold' && running) hold(socket, state);
      const idle = running && workflow === 'idle' && sender && state.status.activeState === 'Idle';
      if (idle && mode === 'zero' && zeroPhase === 2) {
        zeroPhase = 3;
        jobEnd = { mpos: state.status.mpos, wpos: state.status.wpos };
        socket.emit('command', port, 'gcode', 'G53 G0 Z0');
      } else if (idle && zeroPhase === 3 && Number(state.status.mpos.z) === 0) {
        parked = { mpos: state.status.mpos, wpos: state.status.wpos };
        finish();
      } else if (idle && mode !== 'zero') finish();
    }, 100);
    socket.emit('open', port, { controllerType: 'Grbl', baudrate: 115200 }, (err) => {
      if (err) fail(`open: ${err}`);
    });
  });
  socket.on('serialport:read', (line) => log.push(`< ${line}`));
  socket.on('serialport:write', (data) => log.push(`> ${String(data).trim()}`));
  socket.on('sender:status', (s) => {
    if (s.total > 0 && s.sent === s.total && s.received === s.total && s.finishTime > 0) {
      sender = { sent: s.sent, received: s.received, total: s.total };
    }
  });
  socket.on('workflow:state', (w) => {
    workflow = w;
    if (w === 'running' && !running) {
      running = true;
      runningSince = Date.now();
    }
  });
  socket.on('controller:state', (type, s) => {
    state = s;
    const active = s && s.status && s.status.activeState;
    if (!started && active === 'Idle' && mode === 'zero' && zeroPhase === 0) {
      zeroPhase = 1;
      socket.emit('command', port, 'gcode', 'G0 X10 Y20\nG10 L20 P1 X0 Y0 Z0');
    }
    const wco = s && s.status && s.status.wco;
    if (zeroPhase === 1 && active === 'Idle' && wco && Number(wco.x) === 10 && Number(wco.y) === 20) {
      zeroPhase = 2;
      zeroed = { wco: wco, wpos: s.status.wpos };
    }
    if (!started && active === 'Idle' && (mode !== 'zero' || zeroPhase === 2)) {
      started = true;
      socket.emit('command', port, 'gcode:load', 'job.nc', gcode, {}, (err) => {
        if (err) fail(`load: ${err}`);
        socket.emit('command', port, 'gcode:start');
      });
    }
  });
}

// Feed hold 3 s into the job; watch the machine stand still for 0.7 s; resume.
let holdPhase = 0;
let holdAt = 0;
let holdPos = null;
let runningSince = 0;
function hold(socket, s) {
  const now = Date.now();
  const mpos = s.status.mpos;
  if (process.env.PAW_DEBUG) console.error(holdPhase, now - runningSince, s.status.activeState, JSON.stringify(mpos));
  if (holdPhase === 0 && now - runningSince > 3000) {
    holdPhase = 1;
    holdAt = now;
    socket.emit('command', port, 'feedhold');
  } else if (holdPhase === 1 && s.status.activeState === 'Hold' && now - holdAt > 1500) {
    holdPhase = 2;
    holdAt = now;
    holdPos = mpos;
  } else if (holdPhase === 2 && now - holdAt > 700) {
    holds.push({ before: holdPos, after: mpos, state: s.status.activeState });
    holdPhase = 3;
    socket.emit('command', port, 'cyclestart');
  }
}

function finish() {
  console.log(JSON.stringify({
    mpos: state.status.mpos,
    activeState: state.status.activeState,
    sender: { sent: sender.sent, received: sender.received, total: sender.total },
    holds,
    zeroed,
    jobEnd,
    parked,
    log: process.env.PAW_DEBUG ? log : log.slice(-10),
    server: process.env.PAW_DEBUG ? serverLog : '',
  }));
  server.kill();
  fs.unlinkSync(rc);
  process.exit(0);
}

connect(80);
