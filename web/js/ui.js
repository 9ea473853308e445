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

/**
 * What to say when undo (or redo) was refused with `conflict`: the server refuses the newest of
 * your ops once when someone else changed the same part after it, and the next undo passes over
 * it to your earlier ops; once every op left conflicts there is nothing more to undo. The other
 * person's name is the one the server's message gives, when it gives one.
 */
export function undoConflictText(e, redo = false) {
  const msg = e?.message ?? '';
  const keys = redo ? 'Ctrl+Shift+Z' : 'Ctrl+Z';
  if (/every op/i.test(msg))
    return `Nothing more to ${redo ? 'redo' : 'undo'}: each of your edits that is left overlaps a later change by someone else, so they stay.`;
  if (/which stays because it conflicts/.test(msg))
    return `Your last ${redo ? 'undone ' : ''}edit lies under one of your own edits that was passed over and stays, so it was not ${redo ? 'redone' : 'undone'}; press ${keys} again to ${redo ? 'redo' : 'undo'} your earlier edits.`;
  const who = msg.match(/what (.+?) changed at version \d+/)?.[1];
  const whose = who ? `${who}'s` : "someone else's";
  return redo
    ? `The edit you would redo overlaps ${whose} later change, so it was not redone; press ${keys} again to redo your earlier undone edits.`
    : `Your last edit overlaps ${whose} later change, so it was not undone; press ${keys} again to undo your earlier edits.`;
}

/** What to say when an undo's ack has `skipped`: the versions of your ops it passed over. */
export function skippedText(skipped, redo = false) {
  const n = skipped.length;
  const which = n === 1 ? `your edit at version ${skipped[0]}` : `${n} of your edits (versions ${skipped.join(', ')})`;
  return `${redo ? 'Redone' : 'Undone'}: passed over ${which}, which ${n === 1 ? 'overlaps a later change' : 'overlap later changes'} by someone else and ${n === 1 ? 'stays' : 'stay'}.`;
}

// localStorage, when the browser lets the page have it (a private window or blocked site data
// may refuse it, even on reading): without it the page works and remembers nothing.

/** The stored string under `key`, or null. */
export function stored(key) {
  try { return window.localStorage.getItem(key); } catch { return null; }
}

/** Stores `value` under `key` (null removes it); false when the browser refused. */
export function store(key, value) {
  try {
    if (value === null) window.localStorage.removeItem(key);
    else window.localStorage.setItem(key, value);
    return true;
  } catch { return false; }
}

/** Longest display name, in bytes of UTF-8 (docs/protocol.md: set-name and hello's `name`). */
export const MAX_NAME_BYTES = 64;

/**
 * A display name as the server takes it: trimmed, at most MAX_NAME_BYTES bytes of UTF-8 (cut at
 * a character, never inside one); '' when nothing is left.
 */
export function cleanName(name) {
  let out = String(name ?? '');
  if (typeof out.toWellFormed === 'function') out = out.toWellFormed();  // no lone surrogates
  out = out.replace(/\s+/g, ' ').trim();
  const encoder = new TextEncoder();
  while (encoder.encode(out).length > MAX_NAME_BYTES) out = [...out].slice(0, -1).join('');
  return out.trim();
}

export function notify(text, kind = 'error', ms = 6000) {
  const box = document.getElementById('messages');
  const div = document.createElement('div');
  div.className = `message ${kind}`;
  div.textContent = text;
  box.appendChild(div);
  while (box.children.length > 4) box.firstChild.remove();
  setTimeout(() => div.remove(), ms);
  return div;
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

/**
 * A new element: `props` sets `class`, `text` (its text), attributes (`data-*`, `aria-*`, `role`,
 * `for`, `list`) and any other property (`type`, `value`, `onclick`, ...); `children` are
 * appended, null and undefined left out. The panels and dialogs build their DOM with it.
 */
export function el(tag, props = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('data-') || k.startsWith('aria-') || ['role', 'for', 'list'].includes(k)) e.setAttribute(k, v);
    else e[k] = v;
  }
  e.append(...children.filter((c) => c !== null && c !== undefined));
  return e;
}

/** The error object of a failed REST answer (docs/protocol.md, "Errors"), or one that says its status. */
export async function answerError(res) {
  try { return (await res.json()).error ?? { message: `HTTP ${res.status}` }; } catch { return { message: `HTTP ${res.status}` }; }
}
