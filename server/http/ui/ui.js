// The service's web page: pick or drop a model, send it to POST /v1/jobs as one multipart
// request, follow GET /v1/jobs/{id} until it ends (DELETE to cancel), then show what came back.
// Plain JavaScript, no framework, nothing fetched from anywhere but this service. Whatever comes
// from a file or a response reaches the page as text (textContent) or as an attribute value,
// never as HTML.
'use strict';

(() => {
  const KEY_STORAGE = 'vantage.apiKey';
  const POLL_MS = 250;
  const DEFAULT_RETRY_S = 5;  // when a 429 or 503 says no Retry-After
  const MAX_RETRY_S = 120;
  const MAX_DROPPED_FILES = 2000;  // a dropped folder is walked at most this far
  const MODEL_EXTENSIONS = ['glb', 'gltf', 'obj', 'stl', 'ply', 'off', '3mf'];
  const PREVIEWABLE = ['image/png', 'image/jpeg', 'image/webp'];
  const STAGES = ['load', 'prepare', 'roi', 'views', 'render', 'encode'];
  const STAGE_NAMES = {
    load: 'reading the files', prepare: 'welding the mesh', roi: 'regions of interest',
    views: 'choosing the views', render: 'path tracing', encode: 'encoding', done: 'done',
  };

  const $ = (id) => document.getElementById(id);
  const ui = {};
  // One run at a time: `run` counts them, so that a late answer of an earlier run is ignored.
  const state = { files: [], run: 0, job: null, xhr: null, objectUrls: [], busy: false, cancelling: false };

  // ---- small helpers ----------------------------------------------------------------------

  function el(tag, className, text) {
    const e = document.createElement(tag);
    if (className) e.className = className;
    if (text !== undefined) e.textContent = String(text);
    return e;
  }

  function extensionOf(name) {
    const dot = name.lastIndexOf('.');
    return dot < 0 ? '' : name.slice(dot + 1).toLowerCase();
  }

  function formatBytes(n) {
    if (n < 1024) return `${n} B`;
    if (n < 1024 * 1024) return `${(n / 1024).toFixed(1)} KiB`;
    return `${(n / 1024 / 1024).toFixed(1)} MiB`;
  }

  function formatCount(n) {
    return typeof n === 'number' ? n.toLocaleString('en-US') : String(n);
  }

  function formatMs(ms) {
    return ms < 10 ? ms.toFixed(1) : Math.round(ms).toLocaleString('en-US');
  }

  function formatVector(v) {
    if (!Array.isArray(v)) return String(v);
    const names = ['X', 'Y', 'Z'];
    const axis = v.findIndex((c) => Math.abs(Math.abs(c) - 1) < 1e-6);
    const exact = axis >= 0 && v.every((c, i) => i === axis || Math.abs(c) < 1e-6);
    const text = `(${v.map((c) => Number(c).toFixed(3)).join(', ')})`;
    return exact ? `${v[axis] > 0 ? '+' : '−'}${names[axis]} ${text}` : text;
  }

  function sleep(ms) {
    return new Promise((resolve) => setTimeout(resolve, ms));
  }

  function apiKey() {
    try {
      return localStorage.getItem(KEY_STORAGE) || '';
    } catch (e) {
      return '';  // storage refused (a private window's policy): no key
    }
  }

  function authHeaders() {
    const key = apiKey();
    return key ? { Authorization: `Bearer ${key}` } : {};
  }

  /** Seconds from a Retry-After header (seconds or an HTTP date), bounded. */
  function retryAfterSeconds(value) {
    if (!value) return DEFAULT_RETRY_S;
    let s = Number(value);
    if (!Number.isFinite(s)) {
      const date = Date.parse(value);
      s = Number.isFinite(date) ? (date - Date.now()) / 1000 : DEFAULT_RETRY_S;
    }
    return Math.min(MAX_RETRY_S, Math.max(1, Math.ceil(s)));
  }

  /** The API's {"error": {"code", "message"}}, or what can be said without it. */
  function errorOf(answer) {
    try {
      const e = JSON.parse(answer.text).error;
      if (e && typeof e.code === 'string') return { code: e.code, message: String(e.message || '') };
    } catch (ignored) { /* not JSON: described below */ }
    if (answer.status === 0) return { code: 'network', message: 'the service could not be reached, or it closed the connection' };
    return { code: `http_${answer.status}`, message: 'the service answered without an error document' };
  }

  // ---- requests ---------------------------------------------------------------------------

  /** One request with fetch: resolves {status, text, retryAfter}; status 0 when none came. */
  async function request(method, path) {
    try {
      const r = await fetch(path, { method, headers: authHeaders(), cache: 'no-store' });
      return { status: r.status, text: await r.text(), retryAfter: r.headers.get('Retry-After') };
    } catch (e) {
      return { status: 0, text: '', retryAfter: null };
    }
  }

  /** The upload, with XMLHttpRequest for its upload progress (fetch has none). */
  function upload(query, files, onProgress) {
    return new Promise((resolve) => {
      const form = new FormData();
      files.forEach((f, i) => form.append(`file${i}`, f.file, f.name));
      const xhr = new XMLHttpRequest();
      state.xhr = xhr;
      xhr.open('POST', `/v1/jobs${query ? `?${query}` : ''}`);
      const headers = authHeaders();
      Object.keys(headers).forEach((k) => xhr.setRequestHeader(k, headers[k]));
      xhr.upload.onprogress = (e) => { if (e.lengthComputable) onProgress(e.loaded / e.total); };
      const done = (status) => {
        state.xhr = null;
        resolve({ status, text: status ? xhr.responseText : '', retryAfter: status ? xhr.getResponseHeader('Retry-After') : null, aborted: status === -1 });
      };
      xhr.onload = () => done(xhr.status);
      xhr.onerror = () => done(0);
      xhr.onabort = () => done(-1);
      xhr.send(form);
    });
  }

  /**
   * A request that a 429 or 503 answers is sent once more after its Retry-After; the second
   * answer stands.
   */
  async function withOneRetry(send, run) {
    const first = await send();
    if (first.status !== 429 && first.status !== 503) return first;
    const seconds = retryAfterSeconds(first.retryAfter);
    const e = errorOf(first);
    for (let left = seconds; left > 0; --left) {
      if (run !== state.run || state.cancelling) return first;
      setStatus(`The service is busy (${first.status} ${e.code}: ${e.message}). Retrying in ${left} s.`);
      await sleep(1000);
    }
    if (run !== state.run || state.cancelling) return first;
    return send();
  }

  // ---- files ------------------------------------------------------------------------------

  /** Every file of a dropped folder, named by its path below the folder. */
  async function filesOfEntry(entry, prefix, out) {
    if (out.length >= MAX_DROPPED_FILES) return;
    if (entry.isFile) {
      const file = await new Promise((resolve, reject) => entry.file(resolve, reject));
      out.push({ name: prefix + file.name, file });
      return;
    }
    if (!entry.isDirectory) return;
    const reader = entry.createReader();
    for (;;) {
      const batch = await new Promise((resolve, reject) => reader.readEntries(resolve, reject));
      if (!batch.length) break;
      for (const child of batch) await filesOfEntry(child, `${prefix}${entry.name}/`, out);
    }
  }

  async function droppedFiles(dataTransfer) {
    const entries = Array.from(dataTransfer.items || [])
      .map((item) => (item.webkitGetAsEntry ? item.webkitGetAsEntry() : null))
      .filter(Boolean);
    if (!entries.length) return Array.from(dataTransfer.files).map((file) => ({ name: file.name, file }));
    const out = [];
    for (const entry of entries) {
      // A dropped folder's own name is not part of the paths its model refers to.
      if (entry.isDirectory) {
        const reader = entry.createReader();
        for (;;) {
          const batch = await new Promise((resolve, reject) => reader.readEntries(resolve, reject));
          if (!batch.length) break;
          for (const child of batch) await filesOfEntry(child, '', out);
        }
      } else {
        await filesOfEntry(entry, '', out);
      }
    }
    return out;
  }

  function setFiles(files) {
    // The first file of a name wins; the service refuses a name given twice.
    const seen = new Set();
    state.files = files.filter((f) => !seen.has(f.name) && seen.add(f.name));
    ui.fileList.replaceChildren();
    let models = 0;
    for (const f of state.files) {
      const isModel = MODEL_EXTENSIONS.includes(extensionOf(f.name));
      const li = el('li');
      li.append(el('span', 'name', f.name), ' ', el('span', 'role', `(${formatBytes(f.file.size)}${isModel ? ', a model' : ''})`));
      models += isModel ? 1 : 0;
      ui.fileList.append(li);
    }
    if (state.files.length && models === 0) {
      ui.fileList.append(el('li', 'role', 'No file has a model\'s extension: the service decides by content.'));
    }
    if (models > 1) {
      ui.fileList.append(el('li', 'role', `${models} models: the service takes one model per request, with the files it uses.`));
    }
    updateButtons();
  }

  // ---- options ----------------------------------------------------------------------------

  /** The query of the chosen options; a blank field is left out. Throws {field, message}. */
  function optionsQuery() {
    const q = new URLSearchParams();
    const number = (input, name, label) => {
      if (input.validity.badInput) throw { field: input, message: `${label}: not a whole number` };
      const v = input.value.trim();
      if (v !== '') q.append(name, v);
    };
    number(ui.size, 'size', 'Size');
    number(ui.nViews, 'views', 'Views');
    number(ui.spp, 'spp', 'Samples per pixel');
    if (ui.format.value) q.append('format', ui.format.value);
    if (ui.background.value === 'transparent') q.append('background', 'transparent');
    if (ui.background.value === 'colour') q.append('background', ui.colour.value.replace('#', ''));
    if (ui.up.value) q.append('up', ui.up.value);
    q.append('heatmap', 'true');  // the page shows the regions of interest
    return q.toString();
  }

  // ---- what the page shows ----------------------------------------------------------------

  function setStatus(text) {
    ui.status.textContent = text;
  }

  function setProgress(value, label) {
    ui.progress.value = Math.max(0, Math.min(1, value));
    ui.progressLabel.textContent = label;
  }

  function updateButtons() {
    ui.start.disabled = state.busy || state.files.length === 0;
    ui.cancel.disabled = !state.busy;
  }

  function clearResult() {
    state.objectUrls.forEach((u) => URL.revokeObjectURL(u));
    state.objectUrls = [];
    ui.views.replaceChildren();
    ui.heatmapFrame.replaceChildren();
    ui.facts.replaceChildren();
    ui.timings.replaceChildren();
    ui.downloads.replaceChildren();
    ui.resultSection.hidden = true;
  }

  function showError(code, message, detail) {
    ui.errorCode.textContent = code;
    ui.errorMessage.textContent = message;
    ui.errorDetail.textContent = detail || '';
    ui.errorDetail.hidden = !detail;
    ui.errorSection.hidden = false;
  }

  function hideError() {
    ui.errorSection.hidden = true;
  }

  /** What a failed answer means for the person at the page, beyond the API's code and message. */
  function explain(answer, e, what) {
    const status = answer.status;
    if (status === 413) {
      const total = state.files.reduce((n, f) => n + f.file.size, 0);
      const limit = /max_upload_bytes \((\d+)/.exec(e.message);
      return `The upload was ${formatBytes(total)}; the service takes at most ${limit ? formatBytes(Number(limit[1])) : 'what limits.max_upload_bytes allows'} in one request.`;
    }
    if (status === 429 || status === 503) {
      return `The service was still busy after one retry. Retry after ${retryAfterSeconds(answer.retryAfter)} s.`;
    }
    if (status === 404 && what === 'job') {
      return 'The service no longer keeps this job: it keeps a limited number of finished jobs, and forgets them when it restarts.';
    }
    if (status === 401) return 'The API key was refused: enter a valid one above.';
    if (status === 0) return 'Check that the service is running; a connection closed during a large upload can also mean the upload exceeds the limit.';
    return '';
  }

  function failed(answer, what) {
    const e = errorOf(answer);
    showError(e.code, e.message, explain(answer, e, what));
    if (answer.status === 401) showKeySection('This service needs an API key; the one given was refused or there was none.');
    setProgress(ui.progress.value, 'Failed');
    setStatus(`Failed: ${e.code}`);
  }

  function imageBlobUrl(image) {
    const bytes = atob(image.data_base64);
    const array = new Uint8Array(bytes.length);
    for (let i = 0; i < bytes.length; ++i) array[i] = bytes.charCodeAt(i);
    const url = URL.createObjectURL(new Blob([array], { type: image.mime }));
    state.objectUrls.push(url);
    return url;
  }

  function imageExtension(mime) {
    return { 'image/png': 'png', 'image/jpeg': 'jpg', 'image/webp': 'webp', 'image/x-exr': 'exr' }[mime] || 'bin';
  }

  /** An image in its frame: shown when the browser can decode it, else said so. */
  function imageElement(image, alt, url) {
    const frame = el('div', 'image-frame');
    if (PREVIEWABLE.includes(image.mime)) {
      const img = el('img');
      img.alt = alt;
      img.width = image.width;
      img.height = image.height;
      img.src = url;
      frame.append(img);
    } else {
      frame.append(el('p', 'no-preview', `${image.mime} (${image.width} × ${image.height}): a browser cannot show it; download it below.`));
    }
    return frame;
  }

  function addDownload(label, url, fileName) {
    const a = el('a', '', label);
    a.href = url;
    a.download = fileName;
    const li = el('li');
    li.append(a);
    ui.downloads.append(li);
  }

  function addFact(key, label, value) {
    const dt = el('dt', '', label);
    const dd = el('dd', '', value);
    dd.dataset.fact = key;
    ui.facts.append(dt, dd);
  }

  function modelStem(result) {
    const model = state.files.find((f) => MODEL_EXTENSIONS.includes(extensionOf(f.name))) || state.files[0];
    const base = model ? model.name.split('/').pop() : 'model';
    const dot = base.lastIndexOf('.');
    return (dot > 0 ? base.slice(0, dot) : base).replace(/[^A-Za-z0-9._-]+/g, '_') || (result.model.sha256 || 'model').slice(0, 12);
  }

  function showViews(result, stem) {
    const views = (result.views || []).slice().sort((a, b) => a.rank - b.rank);
    views.forEach((v, i) => {
      const n = i + 1;
      const url = imageBlobUrl(v.image);
      const figure = el('figure', 'view');
      figure.dataset.rank = String(v.rank);
      const alt = `View ${n} of ${views.length}: azimuth ${v.azimuth_deg.toFixed(1)}°, elevation ${v.elevation_deg.toFixed(1)}°`;
      figure.append(imageElement(v.image, alt, url));
      const caption = el('figcaption');
      const numbers = el('span', 'numbers');
      numbers.append(el('span', 'azimuth', `azimuth ${v.azimuth_deg.toFixed(1)}°`),
        el('span', 'elevation', `elevation ${v.elevation_deg.toFixed(1)}°`),
        el('span', 'gain', `interest gain ${v.interest_gain.toFixed(3)}`));
      caption.append(el('span', 'rank', `View ${n}`), ' ', numbers);
      figure.append(caption);
      ui.views.append(figure);
      addDownload(`View ${n} (${v.image.width} × ${v.image.height} ${imageExtension(v.image.mime).toUpperCase()})`, url,
        `${stem}-view${n}.${imageExtension(v.image.mime)}`);
    });
  }

  function showHeatmap(result, stem) {
    ui.heatmapFigure.hidden = !result.heatmap;
    if (!result.heatmap) return;
    const url = imageBlobUrl(result.heatmap);
    ui.heatmapFrame.append(imageElement(result.heatmap, 'Regions of interest, blue least to red most interesting', url));
    addDownload('Heat map of the regions of interest', url, `${stem}-heatmap.${imageExtension(result.heatmap.mime)}`);
  }

  function showFacts(result) {
    const m = result.model || {};
    addFact('format', 'Format', m.format);
    addFact('vertices', 'Vertices', formatCount(m.vertices));
    addFact('triangles', 'Triangles', formatCount(m.triangles));
    addFact('components', 'Components', formatCount(m.components));
    addFact('up', 'Up', formatVector(result.up));
    const u = result.up_estimate;
    if (u) {
      const source = { format: 'the format\'s convention', estimated: 'estimated from the geometry', request: 'as asked' }[u.source] || u.source;
      addFact('up_source', 'Up from', `${source} (${u.source})`);
      addFact('up_confidence', 'Up confidence', Number(u.confidence).toFixed(3));
      addFact('up_runner_up', 'Runner-up up', formatVector(u.runner_up));
    }
    if (typeof result.covered_interest === 'number') addFact('covered_interest', 'Interest covered', result.covered_interest.toFixed(3));
    addFact('files', 'Files', (m.files || []).map((f) => `${f.name} (${formatBytes(f.bytes)})`).join(', '));
    addFact('sha256', 'Upload SHA-256', m.sha256 || '');
    ui.facts.lastChild.classList.add('digest');
  }

  function showTimings(result) {
    const t = result.timings_ms || {};
    const total = typeof t.total === 'number' && t.total > 0 ? t.total : STAGES.reduce((s, k) => s + (t[k] || 0), 0);
    const row = (name, ms, className) => {
      const tr = el('tr', className);
      const th = el('th', '', name);
      th.scope = 'row';
      const track = el('div', 'track');
      const bar = el('div', 'bar');
      // CSSOM, not a style attribute: allowed by the page's Content-Security-Policy.
      bar.style.width = `${total > 0 ? Math.min(100, (100 * ms) / total) : 0}%`;
      track.append(bar);
      const cell = el('td');
      cell.append(track);
      tr.dataset.stage = name;
      tr.append(th, cell, el('td', 'ms', `${formatMs(ms)} ms`));
      ui.timings.append(tr);
    };
    for (const stage of STAGES) if (typeof t[stage] === 'number') row(stage, t[stage]);
    if (typeof t.total === 'number') row('total', t.total, 'total');
  }

  function showResult(result) {
    const stem = modelStem(result);
    showViews(result, stem);
    showHeatmap(result, stem);
    showFacts(result);
    showTimings(result);
    const json = new Blob([JSON.stringify(result, null, 2)], { type: 'application/json' });
    const url = URL.createObjectURL(json);
    state.objectUrls.push(url);
    addDownload('The result as JSON', url, `${stem}-result.json`);
    ui.resultSection.hidden = false;
  }

  // ---- the run ----------------------------------------------------------------------------

  function finish(label, statusText) {
    state.busy = false;
    state.job = null;
    state.cancelling = false;
    if (label) ui.progressLabel.textContent = label;
    if (statusText !== undefined) setStatus(statusText);
    updateButtons();
  }

  async function follow(run, id) {
    let lastStage = '';
    for (;;) {
      const answer = await withOneRetry(() => request('GET', `/v1/jobs/${encodeURIComponent(id)}`), run);
      if (run !== state.run) return;
      if (answer.status !== 200) {
        failed(answer, 'job');
        return finish();
      }
      let job;
      try {
        job = JSON.parse(answer.text);
      } catch (e) {
        showError('invalid_response', 'the job\'s status is not JSON');
        return finish('Failed');
      }
      const stage = job.stage || job.status;
      lastStage = stage;
      if (job.status === 'queued') setProgress(0, 'Queued');
      else setProgress(Number(job.progress) || 0, `${stage}: ${STAGE_NAMES[stage] || stage}`);
      if (job.status === 'done') {
        setProgress(1, 'Done');
        showResult(job.result);
        return finish('Done', `Done in ${formatMs((job.result.timings_ms || {}).total || 0)} ms.`);
      }
      if (job.status === 'cancelled') {
        return finish('Cancelled', `Cancelled: the job was stopped${lastStage && lastStage !== 'cancelled' ? ` (last stage: ${lastStage})` : ''}.`);
      }
      if (job.status === 'failed') {
        const e = job.error || {};
        showError(e.code || 'failed', e.message || '');
        return finish('Failed', `Failed: ${e.code || 'failed'}`);
      }
      setStatus(state.cancelling ? 'Cancelling…' : `Job ${id}: ${job.status}.`);
      await sleep(POLL_MS);
      if (run !== state.run) return;
    }
  }

  async function start() {
    let query;
    try {
      query = optionsQuery();
    } catch (e) {
      showError('bad_option', e.message);
      if (e.field) e.field.focus();
      return;
    }
    const run = ++state.run;
    state.busy = true;
    state.cancelling = false;
    updateButtons();
    clearResult();
    hideError();
    ui.progressSection.hidden = false;
    setProgress(0, 'Uploading');
    setStatus(`Sending ${state.files.length} file${state.files.length === 1 ? '' : 's'}.`);
    const files = state.files.slice();
    const answer = await withOneRetry(() => upload(query, files, (f) => {
      if (run === state.run) setProgress(f, `Uploading: ${Math.round(100 * f)} %`);
    }), run);
    if (run !== state.run) return;
    if (answer.aborted || state.cancelling) {
      // Cancelled before the service answered: nothing was queued, or a queued job is
      // unknown to the page (its id never arrived).
      return finish('Cancelled', 'Cancelled before the upload finished.');
    }
    if (answer.status !== 202) {
      failed(answer, 'upload');
      return finish();
    }
    let id;
    try {
      id = JSON.parse(answer.text).id;
    } catch (e) {
      showError('invalid_response', 'the service\'s answer to the upload is not JSON');
      return finish('Failed');
    }
    state.job = id;
    setProgress(0, 'Queued');
    setStatus(`Job ${id} queued.`);
    await follow(run, id);
  }

  async function cancel() {
    if (!state.busy) return;
    state.cancelling = true;
    setStatus('Cancelling…');
    if (state.xhr) {
      state.xhr.abort();
      return;
    }
    if (!state.job) return;
    const id = state.job;
    const answer = await request('DELETE', `/v1/jobs/${encodeURIComponent(id)}`);
    // The poll goes on and shows the job's end: cancelled, or done when it finished first.
    if (answer.status !== 200 && answer.status !== 404) failed(answer, 'job');
  }

  // ---- the API key ------------------------------------------------------------------------

  function showKeySection(reason) {
    ui.keyReason.textContent = reason;
    ui.keySection.hidden = false;
    ui.keyInput.value = apiKey();
    ui.keyForget.disabled = !apiKey();
    ui.keyInput.focus();
  }

  function saveKey() {
    const key = ui.keyInput.value.trim();
    try {
      if (key) localStorage.setItem(KEY_STORAGE, key);
      else localStorage.removeItem(KEY_STORAGE);
    } catch (e) {
      showError('storage', 'this browser refused to store the key');
      return;
    }
    checkKey();
  }

  function forgetKey() {
    try {
      localStorage.removeItem(KEY_STORAGE);
    } catch (e) { /* nothing stored */ }
    ui.keyInput.value = '';
    checkKey();
  }

  /**
   * Whether the service wants a key, and whether the stored one is good: the status of a job
   * that cannot exist (the service's ids are 32 hex digits) answers 401 without a valid key and
   * 404 with one.
   */
  async function checkKey() {
    const answer = await request('GET', '/v1/jobs/0');
    if (answer.status === 401) {
      showKeySection(apiKey()
        ? 'The service refused the stored API key. Enter a valid one; it is kept in this browser\'s local storage.'
        : 'This service needs an API key. It is kept in this browser\'s local storage and sent as Authorization: Bearer.');
      return;
    }
    if (apiKey()) {
      ui.keyReason.textContent = 'The service accepts the stored API key.';
      ui.keySection.hidden = false;
      ui.keyForget.disabled = false;
    } else {
      ui.keySection.hidden = true;
    }
  }

  // ---- wiring -----------------------------------------------------------------------------

  function init() {
    Object.assign(ui, {
      keySection: $('key-section'), keyReason: $('key-reason'), keyInput: $('api-key'), keySave: $('key-save'), keyForget: $('key-forget'),
      dropZone: $('drop-zone'), files: $('files'), fileList: $('file-list'),
      size: $('opt-size'), nViews: $('opt-views'), spp: $('opt-spp'), format: $('opt-format'),
      background: $('opt-background'), colour: $('opt-colour'), colourField: $('colour-field'), up: $('opt-up'),
      start: $('start'), cancel: $('cancel'),
      progressSection: $('progress-section'), progress: $('progress'), progressLabel: $('progress-label'), status: $('status'),
      errorSection: $('error-section'), errorCode: $('error-code'), errorMessage: $('error-message'), errorDetail: $('error-detail'),
      resultSection: $('result-section'), views: $('views'), heatmapFigure: $('heatmap-figure'), heatmapFrame: $('heatmap-frame'),
      facts: $('facts'), timings: $('timings-body'), downloads: $('downloads'),
    });
    ui.files.addEventListener('change', () => setFiles(Array.from(ui.files.files).map((file) => ({ name: file.name, file }))));
    ui.background.addEventListener('change', () => { ui.colourField.hidden = ui.background.value !== 'colour'; });
    ui.start.addEventListener('click', start);
    ui.cancel.addEventListener('click', cancel);
    ui.keySave.addEventListener('click', saveKey);
    ui.keyForget.addEventListener('click', forgetKey);
    ui.keyInput.addEventListener('keydown', (e) => { if (e.key === 'Enter') saveKey(); });
    // A file dropped outside the zone would make the browser leave the page to show it.
    window.addEventListener('dragover', (e) => e.preventDefault());
    window.addEventListener('drop', (e) => e.preventDefault());
    ui.dropZone.addEventListener('dragover', (e) => { e.preventDefault(); ui.dropZone.classList.add('over'); });
    ui.dropZone.addEventListener('dragleave', () => ui.dropZone.classList.remove('over'));
    ui.dropZone.addEventListener('drop', async (e) => {
      e.preventDefault();
      ui.dropZone.classList.remove('over');
      try {
        setFiles(await droppedFiles(e.dataTransfer));
      } catch (err) {
        showError('files', 'the dropped files could not be read');
      }
    });
    setFiles([]);
    checkKey();
  }

  document.addEventListener('DOMContentLoaded', init);
})();
