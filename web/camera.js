// The camera view: the latest image with each anchor's 2D box and symbol.
//
// Reads the stream's `camera` message (subscribed on request, at most ~10/s):
//   {frame, t, width, height, jpeg: base64 JPEG, boxes: [{anchor_id, category, x, y, width, height}]}
// with boxes in that frame's pixels, top-left origin. The image is an <img>
// (#camera) and the boxes an <svg> (#camera-boxes) over it with the same
// viewBox, so both scale together. A daemon without the camera message is
// polled for GET /api/v1/camera.jpg instead (no boxes then).

import { svg, setAttrs, setText, anchorColour } from './util.js';

export class CameraView {
  constructor({ onSelect }) {
    this.img = document.getElementById('camera');
    this.boxes = document.getElementById('camera-boxes');
    this.frame = document.getElementById('camera-frame');
    this.placeholder = document.getElementById('camera-placeholder');
    this.info = document.getElementById('camera-info');
    this.onSelect = onSelect;
    this.rects = new Map();  // anchor_id -> {group, rect, label}
    this.lastImageAt = 0;    // performance.now() of the last image shown
    this.lastFrame = null;
    this.objectUrl = null;
    this.pollTimer = null;
    this.img.addEventListener('error', () => {});  // a bad JPEG: keep the last one, no console noise
  }

  // A `camera` stream message.
  show(message) {
    const width = Number(message.width) || 640;
    const height = Number(message.height) || 480;
    if (typeof message.jpeg === 'string' && message.jpeg) {
      this.img.src = `data:image/jpeg;base64,${message.jpeg}`;
      this.releaseObjectUrl();
    }
    this.setSize(width, height);
    this.drawBoxes(Array.isArray(message.boxes) ? message.boxes : []);
    this.lastImageAt = performance.now();
    this.lastFrame = message.frame;
    this.frame.dataset.hasImage = 'true';
    setText(this.info, `frame ${message.frame} · ${width}×${height}`);
  }

  setSize(width, height) {
    const viewBox = `0 0 ${width} ${height}`;
    if (this.boxes.getAttribute('viewBox') !== viewBox) this.boxes.setAttribute('viewBox', viewBox);
    this.frame.style.aspectRatio = `${width} / ${height}`;
  }

  drawBoxes(boxes) {
    const seen = new Set();
    for (const box of boxes) {
      const id = String(box.anchor_id || '');
      if (!id || seen.has(id)) continue;
      seen.add(id);
      let entry = this.rects.get(id);
      if (!entry) {
        const colour = anchorColour(id);
        const rect = svg('rect', { 'data-anchor-id': id, class: 'box', stroke: colour });
        const label = svg('text', { class: 'box-label', fill: colour });
        const group = svg('g', { class: 'camera-anchor' }, rect, label);
        group.addEventListener('click', () => this.onSelect(id));
        this.boxes.append(group);
        entry = { group, rect, label };
        this.rects.set(id, entry);
      }
      const x = Number(box.x) || 0;
      const y = Number(box.y) || 0;
      setAttrs(entry.rect, { x, y, width: Number(box.width) || 0, height: Number(box.height) || 0 });
      // The symbol above the box, or inside it when the box touches the top.
      setAttrs(entry.label, { x: x + 2, y: y > 14 ? y - 4 : y + 13 });
      setText(entry.label, box.category ? `${id} (${box.category})` : id);
    }
    for (const [id, entry] of this.rects) {
      if (!seen.has(id)) {
        entry.group.remove();
        this.rects.delete(id);
      }
    }
  }

  select(id) {
    for (const [anchorId, entry] of this.rects) entry.group.classList.toggle('selected', anchorId === id);
  }

  // Seconds since the last image, or Infinity before the first.
  imageAge() {
    return this.lastImageAt ? (performance.now() - this.lastImageAt) / 1000 : Infinity;
  }

  // Shows whether the camera is down over the image (from the stats' source state).
  setDown(down, message) {
    this.frame.dataset.down = down ? 'true' : 'false';
    const hasImage = this.frame.dataset.hasImage === 'true';
    this.placeholder.hidden = hasImage && !down;
    setText(this.placeholder, down ? message : hasImage ? '' : 'waiting for an image');
  }

  // Fallback for a daemon whose stream has no `camera` message: poll the
  // latest JPEG once a second; stop when the route does not exist (404).
  startPolling() {
    if (this.pollTimer) return;
    const poll = async () => {
      this.pollTimer = null;
      const ok = await this.fetchStill();
      if (ok !== 'gone') this.pollTimer = setTimeout(poll, 1000);
    };
    poll();
  }

  stopPolling() {
    if (this.pollTimer) clearTimeout(this.pollTimer);
    this.pollTimer = null;
  }

  async fetchStill() {
    let response;
    try {
      response = await fetch('api/v1/camera.jpg', { cache: 'no-store' });
    } catch {
      return 'error';
    }
    if (response.status === 404) return 'gone';
    if (!response.ok) return 'error';
    try {
      const blob = await response.blob();
      const url = URL.createObjectURL(blob);
      this.releaseObjectUrl();
      this.objectUrl = url;
      this.img.src = url;
      this.lastImageAt = performance.now();
      this.frame.dataset.hasImage = 'true';
      setText(this.info, 'still image (no boxes)');
      return 'ok';
    } catch {
      return 'error';
    }
  }

  releaseObjectUrl() {
    if (this.objectUrl) URL.revokeObjectURL(this.objectUrl);
    this.objectUrl = null;
  }
}
