// A minimal RFC 6455 server side over node's 'upgrade' event: text frames out, close and ping
// handled, nothing else (no extensions, no fragmentation). Enough for the dev mock's stream.

import { createHash } from 'node:crypto';

const GUID = '258EAFA5-E914-47DA-95CA-C5AB0DC85B11';

function frame(opcode, payload) {
  const len = payload.length;
  let header;
  if (len < 126) {
    header = Buffer.from([0x80 | opcode, len]);
  } else if (len < 65536) {
    header = Buffer.alloc(4);
    header[0] = 0x80 | opcode; header[1] = 126; header.writeUInt16BE(len, 2);
  } else {
    header = Buffer.alloc(10);
    header[0] = 0x80 | opcode; header[1] = 127; header.writeBigUInt64BE(BigInt(len), 2);
  }
  return Buffer.concat([header, payload]);
}

/** Completes the handshake on `socket` and returns {send(text), close(), onclose}. */
export function acceptWebSocket(req, socket) {
  const key = req.headers['sec-websocket-key'];
  const accept = createHash('sha1').update(key + GUID).digest('base64');
  socket.write('HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n' +
    `Sec-WebSocket-Accept: ${accept}\r\n\r\n`);
  socket.setNoDelay(true);
  const ws = {
    open: true,
    onclose: () => {},
    send(text) {
      // Like the daemon's bounded send queue: a slow client loses messages, the server never waits.
      if (!ws.open || socket.writableLength > 1 << 20) return;
      socket.write(frame(0x1, Buffer.from(text)));
    },
    close(code = 1000) {
      if (!ws.open) return;
      const p = Buffer.alloc(2); p.writeUInt16BE(code, 0);
      socket.end(frame(0x8, p));
      ws.open = false;
      ws.onclose();
    },
  };
  let buf = Buffer.alloc(0);
  socket.on('data', (chunk) => {
    buf = Buffer.concat([buf, chunk]);
    while (buf.length >= 2) {
      const opcode = buf[0] & 0x0f;
      const masked = (buf[1] & 0x80) !== 0;
      let len = buf[1] & 0x7f;
      let off = 2;
      if (len === 126) { if (buf.length < 4) return; len = buf.readUInt16BE(2); off = 4; }
      else if (len === 127) { if (buf.length < 10) return; len = Number(buf.readBigUInt64BE(2)); off = 10; }
      const maskOff = off;
      if (masked) off += 4;
      if (buf.length < off + len) return;
      const payload = Buffer.from(buf.subarray(off, off + len));
      if (masked) for (let i = 0; i < len; i++) payload[i] ^= buf[maskOff + (i % 4)];
      buf = buf.subarray(off + len);
      if (opcode === 0x8) ws.close();
      else if (opcode === 0x9 && ws.open) socket.write(frame(0xa, payload));
      // Text from the client is ignored: the stream is one-way.
    }
  });
  const gone = () => { if (ws.open) { ws.open = false; ws.onclose(); } };
  socket.on('close', gone);
  socket.on('error', gone);
  return ws;
}
