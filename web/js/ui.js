// Small pieces of page chrome: messages in plain words, and what server error codes mean.

const PLAIN = {
  'read-only': 'This link can only view the document: your edit was not applied.',
  conflict: 'Someone else changed the same part since your edit, so it was not undone.',
  'nothing-to-undo': 'You have nothing to undo.',
  'nothing-to-redo': 'You have nothing to redo.',
  'rate-limited': 'You are editing faster than the server accepts; slow down a little.',
  unauthorized: 'This link is not valid (or no longer): ask for a new one.',
  'not-found': 'This document does not exist (it may have been deleted).',
  'too-many-clients': 'This document already has as many people in it as it takes.',
  storage: 'The server could not save your edit; nothing changed. Try again.',
  offline: 'Not connected to the server: your edit was not sent.',
  'connection-lost': 'The connection dropped before the server answered; check whether your edit arrived.',
  'too-large': 'That is more than the server takes in one go.',
  'too-slow': 'The connection was too slow to keep up; reconnecting.',
  internal: 'The server failed on that request (it is logged); try again.',
  busy: 'The server is importing other uploads; try again in a few seconds.',
};

export function plainError(e) {
  if (!e) return 'Something went wrong.';
  const base = PLAIN[e.code];
  const detail = e.message && e.code !== 'read-only' ? ` (${e.pointer ? e.pointer + ': ' : ''}${e.message})` : '';
  if (base) return base + (['conflict', 'invalid-op', 'too-large'].includes(e.code) ? detail : '');
  if (e.code === 'invalid-op' || e.code === 'bad-message') return `The server refused the edit${detail}.`;
  return (e.message || String(e.code || e)) + (e.pointer ? ` (at ${e.pointer})` : '');
}

export function notify(text, kind = 'error', ms = 6000) {
  const box = document.getElementById('messages');
  const div = document.createElement('div');
  div.className = `message ${kind}`;
  div.textContent = text;
  box.appendChild(div);
  while (box.children.length > 4) box.firstChild.remove();
  setTimeout(() => div.remove(), ms);
}

export function pressed(group, selector, value, attribute) {
  for (const b of group.querySelectorAll(selector)) setAttr(b, 'aria-pressed', String(b.dataset[attribute] === value));
}

// Writes that change nothing are skipped: assigning textContent replaces the text node even when
// the text is the same, and that alone makes the browser lay out and paint the page again. On a
// software-composited page that costs milliseconds per message, on the cores that also render.

const drawsQueued = new Set();

/** Calls `area.draw()` at the next animation frame; several requests before it draw once. */
export function requestDraw(area) {
  if (drawsQueued.has(area)) return;
  drawsQueued.add(area);
  requestAnimationFrame(() => { drawsQueued.delete(area); area.draw(); });
}

/** Sets an element's text, if it differs. */
export function setText(el, text) {
  if (el.textContent !== text) el.textContent = text;
}

/** Sets an attribute, if it differs. */
export function setAttr(el, name, value) {
  if (el.getAttribute(name) !== value) el.setAttribute(name, value);
}

/** Sets a form control's value, if it differs. */
export function setValue(el, value) {
  if (el.value !== value) el.value = value;
}
