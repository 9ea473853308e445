// The document as the server holds it, kept in the page: loaded from `welcome` (or `document`)
// and advanced by each op's `effect` in version order (docs/protocol.md: effects only set data,
// so the page never fits a curve or rasterises a brush). Layers are decoded into Float32Arrays,
// row 0 first (layer-space b = 0 at the bottom).
//
// `highlight.selected` is the document's saved key (what select-configuration sets, and where a
// new client starts): which key this page shows and edits is the page's own (Studio.selected),
// never moved by someone else's choice.

/** Texels per side of a layer tile, the unit of restore-tiles effects (core/layer.h). */
export const TILE = 16;

export function decodeFloats(base64) {
  const text = atob(base64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  return new Float32Array(bytes.buffer, 0, bytes.length >> 2);
}

function decodeLayer(json, size, channels) {
  const data = new Float32Array(size * size * channels);
  if ('fill' in json) {
    const fill = Array.isArray(json.fill) ? json.fill : [json.fill];
    for (let i = 0; i < size * size; ++i) for (let c = 0; c < channels; ++c) data[i * channels + c] = fill[c];
  } else {
    data.set(decodeFloats(json.data).subarray(0, data.length));
  }
  return data;
}

function decodeConfig(json, size) {
  return {
    name: json.name,
    key: json.key,
    points: json.points.map((p) => ({ radius: p.radius, tangentLeft: p.tangentLeft ?? 0, tangentRight: p.tangentRight ?? 0 })),
    parameterisation: json.parameterisation ?? 'polar',
    color: decodeLayer(json.color, json.color.width ?? size, 3),
    intensity: decodeLayer(json.intensity, json.intensity.width ?? size, 1),
    // The layers' vector descriptions as the server sent them (docs/protocol.md, "Layers"): the
    // page never rasterises them; it hands them back with a copy of the key (Add key), and the
    // server keeps one only when it is exactly the texels it comes with.
    colorDescription: json.color.description ?? null,
    intensityDescription: json.intensity.description ?? null,
  };
}

function unit(v) {
  const l = Math.hypot(v[0], v[1], v[2]);
  return Math.abs(l - 1) <= 1e-12 ? v : v.map((x) => x / l);
}

/** The mirror's form of a document's JSON (the welcome's, or a set-document effect's). */
function decodeDocument(json, name) {
  const h = json.highlight;
  const size = h.layerSize ?? 128;
  return {
    name,
    scene: {
      diffuse: [0.18, 0.18, 0.18], lights: [{ direction: [0.3, 0.5, 1], color: [1, 1, 1] }], mesh: 'sphere',
      camera: { yaw: 0, pitch: 0, distance: 3, fovY: 40 }, background: [0.05, 0.05, 0.06], tangentRotation: 0,
      ...(json.scene ?? {}),
    },
    highlight: { angles: h.angles, layerSize: size, selected: h.selected ?? 0, configs: h.configs.map((c) => decodeConfig(c, size)) },
  };
}

export class Mirror extends EventTarget {
  constructor() {
    super();
    this.version = -1;
    this.doc = null;
  }

  load(json, version) {
    this.doc = decodeDocument(json, json.name ?? 'untitled');
    this.version = version;
    this.changed({ kind: 'load' });
  }

  changed(detail) { this.dispatchEvent(new CustomEvent('change', { detail })); }

  /** Applies one effect at `version`; effects older than the mirror are ignored (acks can race). */
  apply(effect, version) {
    if (!this.doc || version <= this.version) return false;
    if (version !== this.version + 1) return null;  // a gap: the caller resyncs
    const h = this.doc.highlight;
    const e = effect;
    switch (e.kind) {
      case 'set-curves':
        h.angles = e.angles;
        e.points.forEach((pts, k) => { h.configs[k].points = pts.map((p) => ({ radius: p.radius, tangentLeft: p.tangentLeft ?? 0, tangentRight: p.tangentRight ?? 0 })); });
        break;
      case 'edit-control-point': {
        const p = h.configs[e.config].points[e.index];
        for (const f of ['radius', 'tangentLeft', 'tangentRight']) if (f in e) p[f] = e[f];
        break;
      }
      case 'restore-tiles': {
        const c = h.configs[e.config];
        // Written tiles drop a description; the effect names the one the layer has after them.
        c[`${e.layer}Description`] = (e.layer === 'color' ? e.colorDescription : e.intensityDescription) ?? null;
        const channels = e.layer === 'color' ? 3 : 1;
        const target = e.layer === 'color' ? c.color : c.intensity;
        const n = h.layerSize;
        for (const tile of e.tiles) {
          const texels = decodeFloats(tile.data);
          let i = 0;
          for (let y = tile.y * TILE; y < Math.min(n, tile.y * TILE + TILE); ++y)
            for (let x = tile.x * TILE; x < Math.min(n, tile.x * TILE + TILE); ++x) {
              for (let k = 0; k < channels; ++k) target[(y * n + x) * channels + k] = texels[i + k];
              i += channels;
            }
        }
        break;
      }
      case 'set-layer': {
        // As an effect a set-layer is at the layer's own size, every texel, or 1 x 1, one value
        // for every texel (core's effectOf).
        const n = h.layerSize;
        const c = h.configs[e.config];
        const target = e.layer === 'color' ? c.color : c.intensity;
        const pixels = decodeFloats(e.data);
        c[`${e.layer}Description`] = null;
        if (e.width === 1 && e.height === 1) {
          const channels = e.layer === 'color' ? 3 : 1;
          for (let i = 0; i < target.length; i += channels)
            for (let k = 0; k < channels; ++k) target[i + k] = pixels[k];
        } else if (e.width === n && e.height === n) {
          target.set(pixels.subarray(0, target.length));
        } else {
          return null;  // not an effect: resync
        }
        break;
      }
      case 'add-configuration': {
        const index = e.index === -1 || e.index === undefined ? h.configs.length : e.index;
        h.configs.splice(index, 0, decodeConfig(e.source, h.layerSize));
        h.configs[index].key = unit(h.configs[index].key);
        if (e.select !== undefined) h.selected = e.select;
        else if (index <= h.selected) h.selected += 1;
        break;
      }
      case 'remove-configuration':
        h.configs.splice(e.index, 1);
        if (h.selected > e.index || h.selected >= h.configs.length) h.selected = Math.max(h.selected - 1, 0);
        break;
      case 'select-configuration': h.selected = e.index; break;  // the saved key, not this page's
      case 'set-key-direction': h.configs[e.config].key = unit(e.key); break;
      case 'set-parameterisation': h.configs[e.config].parameterisation = e.parameterisation; break;
      case 'rename-configuration': h.configs[e.config].name = e.name; break;
      case 'set-diffuse': this.doc.scene.diffuse = e.color; break;
      case 'set-lights': this.doc.scene.lights = e.lights; break;
      case 'set-mesh': this.doc.scene.mesh = e.mesh; break;
      case 'set-camera': this.doc.scene.camera = e.camera; break;
      case 'set-background': this.doc.scene.background = e.color; break;
      case 'set-tangent-rotation': this.doc.scene.tangentRotation = e.degrees; break;
      case 'set-document':
        // A restored version: the whole content (its name stays). The page redraws as for a load.
        this.doc = decodeDocument(e, this.doc.name);
        this.version = version;
        this.changed({ kind: 'load', effect: e });
        return true;
      default:
        // An effect kind this page does not know: it cannot follow; the caller reloads.
        return null;
    }
    this.version = version;
    this.changed({ kind: e.kind, effect: e });
    return true;
  }

  /** Configuration `k`, or null. */
  config(k) { return this.doc?.highlight.configs[k] ?? null; }
}
