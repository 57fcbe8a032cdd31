/* SPDX-License-Identifier: GPL-3.0-or-later */
// PNG decoding/encoding (PNG 1.2: 8-bit greyscale, RGB, RGBA, grey+alpha; no interlace — what
// Chromium's screenshots are) on Node's zlib, and the picture checks of the render test:
//   coverage(img, bg, tol)      fraction of pixels whose colour differs from the background bg
//                               by more than tol in some channel (the scene is shown);
//   dark fraction               of those, the fraction darker than a luminance floor (black faces);
//   difference(a, b, t, bg)     pixels whose colours differ by more than t in some channel, counted
//                               against the pixels the scene covers in a or b;
//   mask mismatch               pixels that are scene in one picture and background in the other.
// Usage as a program: node compare_png.js A.png B.png [--bg R,G,B] [--threshold T]
//   prints the figures of the two pictures and their difference (exit 0; 2 on unreadable input).
'use strict';
const fs = require('fs');
const zlib = require('zlib');

const PNG_SIGNATURE = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);

function paeth(a, b, c) {
  const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

// Returns {width, height, data: Uint8Array RGBA}. Throws an Error naming what is wrong.
function decodePNG(buf, name = 'PNG') {
  if (buf.length < 8 || !buf.subarray(0, 8).equals(PNG_SIGNATURE)) throw new Error(`${name}: not a PNG file`);
  let pos = 8, width = 0, height = 0, depth = 0, colour = 0, interlace = 0;
  const idat = [];
  while (pos + 8 <= buf.length) {
    const len = buf.readUInt32BE(pos), type = buf.toString('latin1', pos + 4, pos + 8);
    if (pos + 12 + len > buf.length) throw new Error(`${name}: chunk ${type} truncated at byte ${pos}`);
    const body = buf.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4);
      depth = body[8]; colour = body[9]; interlace = body[12];
    } else if (type === 'IDAT') idat.push(body);
    else if (type === 'IEND') break;
    pos += 12 + len;
  }
  const channels = {0: 1, 2: 3, 4: 2, 6: 4}[colour];
  if (!width || !height || depth !== 8 || !channels || interlace !== 0)
    throw new Error(`${name}: unsupported PNG (${width}x${height}, depth ${depth}, colour type ${colour}, interlace ${interlace})`);
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  if (raw.length < height * (stride + 1)) throw new Error(`${name}: image data truncated`);
  const rows = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)], src = y * (stride + 1) + 1, dst = y * stride;
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? rows[dst + x - channels] : 0;
      const b = y > 0 ? rows[dst - stride + x] : 0;
      const c = x >= channels && y > 0 ? rows[dst - stride + x - channels] : 0;
      const v = raw[src + x];
      let out;
      switch (filter) {
        case 0: out = v; break;
        case 1: out = v + a; break;
        case 2: out = v + b; break;
        case 3: out = v + ((a + b) >> 1); break;
        case 4: out = v + paeth(a, b, c); break;
        default: throw new Error(`${name}: bad filter type ${filter} in row ${y}`);
      }
      rows[dst + x] = out & 255;
    }
  }
  const data = new Uint8Array(width * height * 4);
  for (let i = 0, n = width * height; i < n; i++) {
    const s = i * channels;
    if (channels >= 3) { data[4 * i] = rows[s]; data[4 * i + 1] = rows[s + 1]; data[4 * i + 2] = rows[s + 2]; }
    else data[4 * i] = data[4 * i + 1] = data[4 * i + 2] = rows[s];
    data[4 * i + 3] = channels === 4 ? rows[s + 3] : channels === 2 ? rows[s + 1] : 255;
  }
  return {width, height, data};
}

let crcTable = null;
function crc32(bytes) {
  if (!crcTable) {
    crcTable = new Uint32Array(256);
    for (let n = 0; n < 256; n++) {
      let c = n;
      for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
      crcTable[n] = c >>> 0;
    }
  }
  let c = 0xffffffff;
  for (const b of bytes) c = crcTable[(c ^ b) & 255] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

function chunk(type, body) {
  const head = Buffer.alloc(8);
  head.writeUInt32BE(body.length, 0);
  head.write(type, 4, 'latin1');
  const crc = Buffer.alloc(4);
  crc.writeUInt32BE(crc32(Buffer.concat([head.subarray(4), body])), 0);
  return Buffer.concat([head, body, crc]);
}

// RGBA image -> PNG bytes (filter 0 on every row).
function encodePNG(img) {
  const {width, height, data} = img;
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0); ihdr.writeUInt32BE(height, 4);
  ihdr[8] = 8; ihdr[9] = 6; ihdr[10] = 0; ihdr[11] = 0; ihdr[12] = 0;
  const raw = Buffer.alloc(height * (width * 4 + 1));
  for (let y = 0; y < height; y++)
    Buffer.from(data.buffer, data.byteOffset + y * width * 4, width * 4).copy(raw, y * (width * 4 + 1) + 1);
  return Buffer.concat([PNG_SIGNATURE, chunk('IHDR', ihdr), chunk('IDAT', zlib.deflateSync(raw)), chunk('IEND', Buffer.alloc(0))]);
}

function readPNG(file) { return decodePNG(fs.readFileSync(file), file); }

function channelDistance(d, i, rgb) {
  return Math.max(Math.abs(d[i] - rgb[0]), Math.abs(d[i + 1] - rgb[1]), Math.abs(d[i + 2] - rgb[2]));
}

// Mask of the pixels that are not background (1) and the figures of one picture.
// darkLuminance: a covered pixel whose Rec. 709 luma (0..255) is below it counts as dark.
function pictureFigures(img, bg, tol, darkLuminance) {
  const n = img.width * img.height, mask = new Uint8Array(n), d = img.data;
  let covered = 0, dark = 0;
  for (let p = 0; p < n; p++) {
    if (channelDistance(d, 4 * p, bg) > tol) {
      mask[p] = 1; covered++;
      const luma = 0.2126 * d[4 * p] + 0.7152 * d[4 * p + 1] + 0.0722 * d[4 * p + 2];
      if (luma < darkLuminance) dark++;
    }
  }
  const corners = [0, img.width - 1, n - img.width, n - 1].map(p => [d[4 * p], d[4 * p + 1], d[4 * p + 2]]);
  return {mask, covered, coverage: covered / n, dark_fraction: covered ? dark / covered : 0, corners};
}

// Difference of two pictures of the same size. A pixel differs when some channel differs by
// more than threshold; the fraction is taken over the pixels covered in a or in b (so a small
// scene in a large viewport is judged on its own pixels). Returns the figures and a diff image
// (grey: agreeing scene, red: differing pixel, black: background in both).
function difference(a, b, threshold, bg, bgTol) {
  if (a.width !== b.width || a.height !== b.height)
    throw new Error(`pictures differ in size: ${a.width}x${a.height} and ${b.width}x${b.height}`);
  const n = a.width * a.height, out = new Uint8Array(4 * n);
  let differing = 0, union = 0, maskMismatch = 0;
  for (let p = 0, i = 0; p < n; p++, i += 4) {
    const ca = channelDistance(a.data, i, bg) > bgTol, cb = channelDistance(b.data, i, bg) > bgTol;
    if (ca || cb) union++;
    if (ca !== cb) maskMismatch++;
    const dist = Math.max(Math.abs(a.data[i] - b.data[i]), Math.abs(a.data[i + 1] - b.data[i + 1]), Math.abs(a.data[i + 2] - b.data[i + 2]));
    out[i + 3] = 255;
    if (dist > threshold) { differing++; out[i] = 255; }
    else if (ca || cb) out[i] = out[i + 1] = out[i + 2] = 96;
  }
  return {
    differing, union, mask_mismatch: maskMismatch,
    differing_fraction: union ? differing / union : (differing ? 1 : 0),
    mask_mismatch_fraction: union ? maskMismatch / union : (maskMismatch ? 1 : 0),
    image: {width: a.width, height: a.height, data: out},
  };
}

module.exports = {decodePNG, encodePNG, readPNG, pictureFigures, difference};

if (require.main === module) {
  const args = process.argv.slice(2);
  let bg = [51, 64, 77], threshold = 32;
  const files = [];
  for (let i = 0; i < args.length; i++) {
    if (args[i] === '--bg') bg = args[++i].split(',').map(Number);
    else if (args[i] === '--threshold') threshold = Number(args[++i]);
    else files.push(args[i]);
  }
  if (files.length !== 2) { console.error('usage: node compare_png.js A.png B.png [--bg R,G,B] [--threshold T]'); process.exit(2); }
  try {
    const [a, b] = files.map(readPNG);
    for (const [f, img] of [[files[0], a], [files[1], b]]) {
      const s = pictureFigures(img, bg, 8, 10);
      console.log(`${f}: ${img.width}x${img.height}, coverage ${(100 * s.coverage).toFixed(2)} %, dark ${(100 * s.dark_fraction).toFixed(2)} % of the scene`);
    }
    const d = difference(a, b, threshold, bg, 8);
    console.log(`difference: ${d.differing} pixels over ${threshold} (${(100 * d.differing_fraction).toFixed(3)} % of ${d.union} scene pixels), silhouettes differ on ${d.mask_mismatch}`);
  } catch (e) { console.error(`compare_png: ${e.message}`); process.exit(2); }
}
