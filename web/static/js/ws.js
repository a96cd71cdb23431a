// The live stream /api/v1/stream: JSON text messages dispatched on the bus by their "type",
// reconnecting with capped exponential backoff. Browsers cannot set headers on a WebSocket, so
// the token goes in ?token= (API.md).

import { token } from './api.js';
import { bus } from './store.js';

export function connectStream() {
  let ws = null;
  let attempt = 0;
  let timer = null;
  let stopped = false;

  const setStatus = (s) => bus.emit('ws-status', s);

  function open() {
    if (stopped) return;
    const proto = location.protocol === 'https:' ? 'wss' : 'ws';
    const t = token.get();
    const url = `${proto}://${location.host}/api/v1/stream${t ? `?token=${encodeURIComponent(t)}` : ''}`;
    setStatus(attempt === 0 ? 'connecting' : 'reconnecting');
    try {
      ws = new WebSocket(url);
    } catch {
      schedule();
      return;
    }
    ws.onopen = () => {
      attempt = 0;
      setStatus('open');
      bus.emit('ws-open');
    };
    ws.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch { return; }
      if (msg && typeof msg.type === 'string') bus.emit(msg.type, msg);
    };
    ws.onclose = () => {
      ws = null;
      if (!stopped) schedule();
    };
    ws.onerror = () => { /* onclose follows */ };
  }

  function schedule() {
    setStatus('reconnecting');
    const delay = Math.min(5000, 500 * 2 ** attempt) * (0.75 + Math.random() * 0.5);
    attempt = Math.min(attempt + 1, 6);
    clearTimeout(timer);
    timer = setTimeout(open, delay);
  }

  open();
  return {
    close() {
      stopped = true;
      clearTimeout(timer);
      if (ws) ws.close();
      setStatus('closed');
    },
    /** Reconnects now (e.g. after the token changed). */
    restart() {
      clearTimeout(timer);
      attempt = 0;
      if (ws) { ws.onclose = null; ws.close(); ws = null; }
      stopped = false;
      open();
    },
  };
}
