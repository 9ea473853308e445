// The drawer: a collapsible side panel at the right edge of the studio, beside the five areas of
// the paper's Figure 3 (which keep their places and shrink the 3D view's column to make room).
// It holds review panels as tabs (ARIA tabs: Left and Right move between them); while it is
// closed, a rail at the same edge has a button per panel that opens it there. A module adds its
// panel with addTab() and opens it with show(). It is generic: it knows nothing of what a panel
// shows. Which tab was open (or none) is kept in localStorage, so a reload keeps the drawer as the
// artist left it.
import { setAttr, store, stored } from './ui.js';

/** The localStorage key of the drawer's open tab ('' when closed). */
export const DRAWER_STORAGE = 'glint-drawer';

export class Drawer extends EventTarget {
  /**
   * `layout`: the studio's Layout, asked to fit the columns again when the drawer opens or closes.
   * The container is #drawer with its tab list #drawer-tabs and close button #drawer-close; the
   * rail, shown while the drawer is closed, is #drawer-rail.
   */
  constructor(layout, root = document) {
    super();
    this.layout = layout;
    this.root = root;
    this.el = root.getElementById('drawer');
    this.tabList = root.getElementById('drawer-tabs');
    this.rail = root.getElementById('drawer-rail');
    this.tabs = new Map();  // id -> {tab, panel, toggles}
    this.open = null;
    this.remembered = stored(DRAWER_STORAGE) || '';
    root.getElementById('drawer-close').addEventListener('click', () => this.hide());
    this.tabList.addEventListener('keydown', (e) => this.tabKey(e));
  }

  /**
   * Adds a tab: `panel` (an element) is its content, `label` its name, `title` what its rail
   * button says on hover, and `toggles` buttons elsewhere that open and close the drawer on it
   * (aria-expanded follows; the rail's button, #drawer-open-ID, is one). A tab that was open when
   * the page was left opens again.
   */
  addTab({ id, label, panel, title = '', toggles = [] }) {
    const opener = this.root.createElement('button');
    opener.id = `drawer-open-${id}`;
    opener.type = 'button';
    opener.textContent = label;
    opener.title = title || label;
    this.rail.append(opener);
    toggles = [opener, ...toggles];
    const tab = this.root.createElement('button');
    tab.id = `drawer-tab-${id}`;
    tab.type = 'button';
    tab.textContent = label;
    tab.setAttribute('role', 'tab');
    tab.setAttribute('aria-controls', panel.id);
    tab.setAttribute('aria-selected', 'false');
    tab.tabIndex = -1;
    tab.addEventListener('click', () => this.show(id));
    panel.setAttribute('role', 'tabpanel');
    panel.setAttribute('aria-labelledby', tab.id);
    panel.hidden = true;
    this.tabList.append(tab);
    this.el.append(panel);
    for (const t of toggles) {
      t.setAttribute('aria-controls', 'drawer');
      t.setAttribute('aria-expanded', 'false');
      t.addEventListener('click', () => this.toggle(id));
    }
    this.tabs.set(id, { tab, panel, toggles });
    if (this.remembered === id) this.show(id, { focus: false });
  }

  /** Opens the drawer on tab `id` (focus: move the keyboard focus to its tab). */
  show(id, { focus = false } = {}) {
    if (!this.tabs.has(id)) return;
    // The rail hides while the drawer is open: a focus on its button goes to the tab shown.
    const fromRail = this.rail.contains(document.activeElement);
    const was = this.open;
    this.open = id;
    this.el.hidden = false;
    for (const [k, t] of this.tabs) {
      const on = k === id;
      t.panel.hidden = !on;
      setAttr(t.tab, 'aria-selected', String(on));
      t.tab.tabIndex = on ? 0 : -1;
      for (const b of t.toggles) setAttr(b, 'aria-expanded', String(on));
    }
    store(DRAWER_STORAGE, id);
    this.layout?.apply();
    if (focus || fromRail) this.tabs.get(id).tab.focus();
    if (was !== id) this.dispatchEvent(new CustomEvent('change', { detail: { open: id, was } }));
  }

  /** Closes the drawer. */
  hide() {
    if (this.open === null) return;
    const was = this.open;
    const focusWasInside = this.el.contains(document.activeElement);
    this.open = null;
    this.el.hidden = true;
    for (const t of this.tabs.values()) for (const b of t.toggles) setAttr(b, 'aria-expanded', 'false');
    store(DRAWER_STORAGE, '');
    this.layout?.apply();
    // The focus goes back to what opened the drawer rather than to the page's top.
    if (focusWasInside) this.tabs.get(was).toggles[0]?.focus();
    this.dispatchEvent(new CustomEvent('change', { detail: { open: null, was } }));
  }

  /** Opens the drawer on tab `id`, or closes it when that tab is the one open. */
  toggle(id) {
    if (this.open === id) this.hide();
    else this.show(id);
  }

  /** Whether tab `id` is the one shown. */
  isOpen(id) { return this.open === id; }

  /** The tabs pattern: Left and Right (Home, End) move to the other tabs and show them. */
  tabKey(e) {
    const ids = [...this.tabs.keys()];
    const at = ids.indexOf(this.open);
    const next = { ArrowLeft: at - 1, ArrowRight: at + 1, Home: 0, End: ids.length - 1 }[e.key];
    if (next === undefined || !ids.length) return;
    e.preventDefault();
    this.show(ids[(next + ids.length) % ids.length], { focus: true });
  }
}
