// The qsn3d web page: plain JavaScript over the HTTP API (docs/service.md), no framework, no build step.
// Every value from the API is put in the page as text (textContent), never as HTML.
"use strict";

const $ = (id) => document.getElementById(id);

const state = {
  scenes: [],          // summaries from GET /scenes, oldest first
  current: null,       // the id of the scene on show
  clusters: [],        // GET /scenes/{current}/clusters?cells=true, when the scene kept its clusters
  view: { width: 640, height: 480 },  // the camera image their squares are in (the capture's own camera)
  chosen: null,        // the number of the cluster chosen to label
  models: [],          // GET /models: their status
  active: null,        // the active model's name
  categories: new Set(),  // the categories given or known this session (the label list)
  polling: null,       // the name of the model whose training the page follows
};

// --- talking to the API ------------------------------------------------------------------------

class ApiError extends Error {
  constructor(message, body = null) {
    super(message);
    this.body = body;   // the error's JSON body, e.g. POST /ask's {"detail", "suggestions"}
  }
}

// The text of an error body's "detail": a string, or FastAPI's list of validation errors.
function detailText(detail) {
  if (typeof detail === "string") return detail;
  if (Array.isArray(detail)) {
    return detail.map((e) => (e && e.msg ? `${(e.loc || []).join(".")}: ${e.msg}` : JSON.stringify(e))).join("; ");
  }
  return JSON.stringify(detail);
}

// --- the token, when the service wants one (qsn3d serve --token-file) --------------------------

const TOKEN_KEY = "qsn3d-token";   // sessionStorage: forgotten when the tab is closed
let tokenAsked = null;             // the pending prompt, shared by requests that got 401 together

function token() {
  return sessionStorage.getItem(TOKEN_KEY);
}

// Asks for a token in the page's dialog; resolves with it once the user gives one.
function askForToken(reason) {
  if (!tokenAsked) {
    tokenAsked = new Promise((resolve) => {
      const dialog = $("token-dialog");
      $("token-reason").textContent = reason;
      $("token-input").value = "";
      const done = (event) => {
        event.preventDefault();
        const given = $("token-input").value.trim();
        if (!given) return;
        $("token-form").removeEventListener("submit", done);
        sessionStorage.setItem(TOKEN_KEY, given);
        dialog.close();
        tokenAsked = null;
        resolve(given);
      };
      $("token-form").addEventListener("submit", done);
      dialog.showModal();
      $("token-input").focus();
    });
  }
  return tokenAsked;
}

// fetch() with the token, asking for one (again) while the service answers 401.
async function authorizedFetch(path, options = {}) {
  for (;;) {
    const headers = new Headers(options.headers || {});
    if (token()) headers.set("authorization", `Bearer ${token()}`);
    const response = await fetch(path, { ...options, headers });
    if (response.status !== 401) return response;
    let reason = "This service needs a token.";
    try { reason = (await response.json()).detail || reason; } catch { /* not JSON */ }
    if (token()) sessionStorage.removeItem(TOKEN_KEY);
    await askForToken(reason);
  }
}

async function api(path, options = {}) {
  let response;
  try {
    response = await authorizedFetch(path, options);
  } catch (error) {
    throw new ApiError(`the service did not answer (${error.message})`);
  }
  const type = response.headers.get("content-type") || "";
  const body = type.includes("json") ? await response.json() : await response.text();
  if (!response.ok) {
    const detail = body && typeof body === "object" && "detail" in body ? detailText(body.detail) : String(body);
    throw new ApiError(`${response.status}: ${detail}`, body);
  }
  return body;
}

function showError(error) {
  $("error-text").textContent = error instanceof ApiError ? error.message : `error: ${error.message || error}`;
  $("error").hidden = false;
}

function clearError() {
  $("error").hidden = true;
  $("error-text").textContent = "";
}

function pictureUrl(id, view, format = "svg") {
  return `/scenes/${encodeURIComponent(id)}/render?view=${view}&format=${format}`;
}

// An <img> of a picture; when it cannot be drawn, the API's reason is shown instead.
function showPicture(img, id, view) {
  img.classList.remove("failed");
  img.alt = `${view} view of ${id} (drawing…)`;
  img.onerror = async () => {
    img.classList.add("failed");
    try {
      await api(pictureUrl(id, view));
      img.alt = `${view} view of ${id} could not be shown`;
    } catch (error) {
      img.alt = `${view} view of ${id}: ${error.message}`;
      showError(error);
    }
  };
  img.onload = () => { img.alt = `${view} view of ${id}`; };
  if (!token()) {
    img.src = pictureUrl(id, view);
    return;
  }
  // An <img> cannot send the token: the picture is fetched with it and shown from a blob.
  authorizedFetch(pictureUrl(id, view)).then(async (response) => {
    if (!response.ok) throw new Error(String(response.status));
    if (img.src.startsWith("blob:")) URL.revokeObjectURL(img.src);
    img.src = URL.createObjectURL(await response.blob());
  }).catch(() => img.onerror());
}

// A PNG or SVG link: with a token, the file is fetched with it and opened from a blob.
async function openPicture(event) {
  if (!token()) return;
  event.preventDefault();
  try {
    const response = await authorizedFetch(event.currentTarget.href);
    if (!response.ok) throw new ApiError(`${response.status}: the picture could not be drawn`);
    window.open(URL.createObjectURL(await response.blob()), "_blank");
  } catch (error) {
    showError(error);
  }
}

// --- the list of stored scenes -----------------------------------------------------------------

async function loadScenes() {
  const listing = await api("/scenes");
  state.scenes = listing.scenes;
  $("scene-count").textContent = listing.count === 1 ? "1 scene" : `${listing.count} scenes`;
  const list = $("scene-list");
  list.replaceChildren();
  for (const scene of [...listing.scenes].reverse()) {   // the newest first
    const item = document.createElement("li");
    const link = document.createElement("a");
    link.href = `#/scene/${encodeURIComponent(scene.id)}`;
    link.dataset.id = scene.id;
    const id = document.createElement("strong");
    id.textContent = scene.id;
    const name = document.createElement("span");
    name.className = "scene-name";
    name.textContent = scene.name || "(no name)";
    const meta = document.createElement("span");
    meta.className = "muted";
    meta.textContent = `${scene.objects} objects`;
    link.append(id, name, meta);
    if (scene.id === state.current) link.classList.add("current");
    item.append(link);
    list.append(item);
  }
  fillDiffSelects();
}

function fillDiffSelects() {
  for (const [select, fallback] of [[$("diff-before"), -2], [$("diff-after"), -1]]) {
    const chosen = select.value;
    select.replaceChildren();
    for (const scene of state.scenes) {
      const option = document.createElement("option");
      option.value = scene.id;
      option.textContent = scene.name ? `${scene.id} — ${scene.name}` : scene.id;
      select.append(option);
    }
    const ids = state.scenes.map((s) => s.id);
    if (ids.includes(chosen)) select.value = chosen;
    else if (ids.length) select.value = ids[Math.max(0, ids.length + fallback)];
  }
}

// --- uploading ---------------------------------------------------------------------------------

async function upload(event) {
  event.preventDefault();
  clearError();
  const file = $("upload-file").files[0];
  if (!file) {
    showError(new ApiError("choose a scene JSON or a point cloud file first"));
    return;
  }
  const form = new FormData();
  const isDepth = isDepthImage(file);
  if (isDepth) {
    // A depth image goes with its camera's intrinsics (the service says so when they are missing).
    form.append("depth", file, file.name);
    const intrinsics = $("upload-intrinsics").files[0];
    const colour = $("upload-colour").files[0];
    if (intrinsics) form.append("intrinsics", intrinsics, intrinsics.name);
    if (colour) form.append("colour", colour, colour.name);
    if ($("upload-depth-scale").value.trim()) form.append("depth_scale", $("upload-depth-scale").value.trim());
  } else {
    form.append("file", file, file.name);
  }
  const isCloud = isDepth || /\.(pcd|ply)$/i.test(file.name);
  $("upload-status").textContent = isCloud
    ? `perceiving ${file.name}… (the first capture may take a while)` : `storing ${file.name}…`;
  $("upload-button").disabled = true;
  try {
    const created = await api("/scenes", { method: "POST", body: form });
    const aside = created.rejected && created.rejected.length ? `, ${created.rejected.length} set aside` : "";
    const by = created.model ? `, perceived with ${created.model}` : "";
    $("upload-status").textContent = `stored ${file.name} as ${created.id} (${created.objects.length} objects${aside}${by})`;
    $("upload-form").reset();
    showDepthFields();
    await loadScenes();
    location.hash = `#/scene/${encodeURIComponent(created.id)}`;
  } catch (error) {
    $("upload-status").textContent = `${file.name} was not stored`;
    showError(error);
  } finally {
    $("upload-button").disabled = false;
  }
}

function isDepthImage(file) {
  return Boolean(file) && /\.(png|pgm)$/i.test(file.name);
}

// The intrinsics, colour image and depth scale of a depth image: shown when one is chosen.
function showDepthFields() {
  $("depth-fields").hidden = !isDepthImage($("upload-file").files[0]);
}

// --- one scene ---------------------------------------------------------------------------------

async function showScene(id) {
  state.current = id;
  for (const link of document.querySelectorAll("#scene-list a")) {
    link.classList.toggle("current", link.dataset.id === id);
  }
  $("scene-title").textContent = id;
  $("scene-meta").textContent = "";
  showRejected([]);
  $("narrative-a").textContent = "…";
  $("narrative-b").textContent = "…";
  $("facts").textContent = "…";
  $("ask-answer").replaceChildren();
  hideClusters();
  for (const view of ["top", "camera"]) {
    showPicture($(`picture-${view}`), id, view);
    $(`picture-${view}-png`).href = pictureUrl(id, view, "png");
    $(`picture-${view}-svg`).href = pictureUrl(id, view, "svg");
  }
  const [stored, described, facts] = await Promise.all([
    api(`/scenes/${encodeURIComponent(id)}`),
    api(`/scenes/${encodeURIComponent(id)}/describe`),
    api(`/scenes/${encodeURIComponent(id)}/facts`),
  ]);
  if (state.current !== id) return;   // another scene was chosen meanwhile
  $("scene-title").textContent = stored.name ? `${id} — ${stored.name}` : id;
  const categories = stored.objects.map((o) => o.category).join(", ");
  const tags = stored.tags.length ? ` · tags: ${stored.tags.join(", ")}` : "";
  const model = stored.model ? ` · perceived with ${stored.model}` : "";
  $("scene-meta").textContent = `${stored.objects.length} objects (${categories}) · ${stored.time}${tags}${model}`;
  showRejected(stored.rejected || []);
  $("narrative-a").textContent = described.narratives.A || "(no narrative)";
  $("narrative-b").textContent = described.narratives.B || "(no narrative)";
  $("facts").textContent = facts;
  // A scene perceived in a capture here kept its clusters: they can be labelled.
  if (stored.model) await loadClusters(id);
}

// --- teaching: the clusters of a scene, their labels ------------------------------------------

const SVG = "http://www.w3.org/2000/svg";
const CELL = 8;   // pixels: the squares of GET /scenes/{id}/clusters?cells=true
const PALETTE = ["#d1495b", "#edae49", "#00798c", "#30638e", "#8f2d56", "#6a994e", "#bc6c25", "#7b2cbf",
  "#f28482", "#2a9d8f"];
// Clusters not labelled yet: pale, one colour each so that neighbours stand apart.
const PALE = ["#9ec5e8", "#b9e0a5", "#f6d7a7", "#d5b8e8", "#a8dadc", "#f4b6c2", "#c9d6a3", "#f1c9a0"];

function clusterColour(cluster) {
  if (!cluster.label) return PALE[cluster.n % PALE.length];
  return cluster.label === "clutter" ? "#9aa1a9" : categoryColour(cluster.label);
}

// A colour of its own for each category, the same on every scene of this visit: given in the order the
// categories are first drawn, so that the first ten labelled ones never share one.
const colours = new Map();
function categoryColour(category) {
  if (!colours.has(category)) colours.set(category, PALETTE[colours.size % PALETTE.length]);
  return colours.get(category);
}

function hideClusters() {
  state.clusters = [];
  state.chosen = null;
  $("teach-card").hidden = true;
  $("cluster-view").replaceChildren();
  $("cluster-list").replaceChildren();
  $("label-status").textContent = "";
  chooseCluster(null);
}

async function loadClusters(id) {
  const listing = await api(`/scenes/${encodeURIComponent(id)}/clusters?cells=true`);
  if (state.current !== id) return;
  state.clusters = listing.clusters;
  state.view = listing.view || { width: 640, height: 480 };
  for (const cluster of state.clusters) if (cluster.label && cluster.label !== "clutter") state.categories.add(cluster.label);
  $("teach-card").hidden = false;
  fillCategories();
  fillPerceiveModels();
  drawClusters();
  chooseCluster(null);
}

// One SVG path of a cluster's squares, a rectangle per run of squares along a row.
function cellsPath(cells) {
  const parts = [];
  let i = 0;
  while (i < cells.length) {
    const [column, row] = cells[i];
    let run = 1;
    while (i + run < cells.length && cells[i + run][1] === row && cells[i + run][0] === column + run) run += 1;
    parts.push(`M${column * CELL} ${row * CELL}h${run * CELL}v${CELL}h${-run * CELL}z`);
    i += run;
  }
  return parts.join("");
}

function clusterName(cluster) {
  return cluster.label || (cluster.guess ? `${cluster.guess}?` : "?");
}

// The clusters in the camera view: the farthest first, so that a nearer one is on top, as the camera sees it.
function drawClusters() {
  const view = $("cluster-view");
  view.replaceChildren();
  // The capture's own camera image (a depth image's intrinsics), else Kinect v1's 640x480.
  const { width, height } = state.view;
  view.setAttribute("viewBox", `0 0 ${width} ${height}`);
  view.dataset.width = String(width);
  view.dataset.height = String(height);
  const order = [...state.clusters].sort((a, b) => b.centre[2] - a.centre[2]);
  const labels = [];
  for (const cluster of order) {
    if (!cluster.cells || !cluster.cells.length) continue;
    const path = document.createElementNS(SVG, "path");
    path.setAttribute("d", cellsPath(cluster.cells));
    path.dataset.n = String(cluster.n);
    path.classList.add("cluster");
    if (!cluster.label) path.classList.add("unlabelled");
    else if (cluster.label === "clutter") path.classList.add("clutter");
    else path.classList.add("labelled");
    path.setAttribute("fill", clusterColour(cluster));
    if (cluster.n === state.chosen) path.classList.add("selected");
    const title = document.createElementNS(SVG, "title");
    title.textContent = `cluster ${cluster.n}: ${clusterName(cluster)}`;
    path.append(title);
    path.addEventListener("click", () => chooseCluster(cluster.n));
    view.append(path);
    // Its name above its topmost squares.
    const top = Math.min(...cluster.cells.map(([, row]) => row));
    const columns = cluster.cells.filter(([, row]) => row === top).map(([column]) => column);
    const text = document.createElementNS(SVG, "text");
    text.classList.add("cluster-label");
    if (!cluster.label) text.classList.add("guess");
    text.dataset.n = String(cluster.n);
    const left = Math.min(...columns) * CELL;
    if (left > width * 0.75) {   // near the right edge: the name ends at the cluster's right instead
      text.setAttribute("text-anchor", "end");
      text.setAttribute("x", String(Math.min(width - 4, (Math.max(...columns) + 1) * CELL)));
    } else {
      text.setAttribute("x", String(Math.max(4, left)));
    }
    text.setAttribute("y", String(Math.max(14, top * CELL - 3)));
    text.textContent = `${cluster.n}: ${clusterName(cluster)}`;
    labels.push(text);
  }
  view.append(...labels);
  view.dataset.scene = state.current;
  listClusters();
}

function listClusters() {
  const list = $("cluster-list");
  list.replaceChildren();
  for (const cluster of state.clusters) {
    const item = document.createElement("li");
    const button = document.createElement("button");
    button.type = "button";
    button.dataset.n = String(cluster.n);
    if (cluster.n === state.chosen) button.classList.add("selected");
    const swatch = document.createElement("span");
    swatch.className = "swatch";
    swatch.style.background = clusterColour(cluster);
    const [w, h, d] = cluster.size;
    const text = document.createElement("span");
    text.className = cluster.label ? "cluster-text labelled" : "cluster-text";
    text.textContent = `${cluster.label || "not labelled"} · guess ${cluster.guess || "none"} `
      + `${cluster.confidence.toFixed(2)} · ${w.toFixed(2)} × ${h.toFixed(2)} × ${d.toFixed(2)} m`;
    button.append(swatch, text);
    button.addEventListener("click", () => chooseCluster(cluster.n));
    item.append(button);
    list.append(item);
  }
  const labelled = state.clusters.filter((c) => c.label).length;
  $("cluster-view").dataset.labelled = String(labelled);
}

function chooseCluster(n) {
  state.chosen = n;
  const cluster = state.clusters.find((c) => c.n === n);
  for (const id of ["label-button", "clutter-button", "unlabel-button"]) $(id).disabled = !cluster;
  for (const element of document.querySelectorAll("#cluster-view .cluster, #cluster-list button")) {
    element.classList.toggle("selected", Number(element.dataset.n) === n);
  }
  if (!cluster) {
    $("cluster-info").textContent = "No cluster chosen: click one in the camera view or the list.";
    $("unlabel-button").disabled = true;
    return;
  }
  const [x, y, z] = cluster.centre;
  const [w, h, d] = cluster.size;
  $("cluster-info").textContent = `Cluster ${cluster.n}: ${cluster.label ? `labelled ${cluster.label}` : "not labelled"}`
    + ` · the model's guess ${cluster.guess || "none"} (${cluster.confidence.toFixed(2)}) · at x ${x.toFixed(2)},`
    + ` z ${z.toFixed(2)} m, ${w.toFixed(2)} × ${h.toFixed(2)} × ${d.toFixed(2)} m, ${cluster.points} points`;
  $("unlabel-button").disabled = !cluster.label;
  const preset = cluster.label && cluster.label !== "clutter" ? cluster.label
    : cluster.guess && state.categories.has(cluster.guess) ? cluster.guess : null;
  if (preset) $("label-select").value = preset;
  $("label-new").value = "";
}

// The categories to choose from: those of the models here and those given as labels (clutter has its button).
function fillCategories() {
  for (const model of state.models) for (const category of model.categories) state.categories.add(category);
  state.categories.delete("clutter");
  const select = $("label-select");
  const chosen = select.value;
  select.replaceChildren();
  for (const category of [...state.categories].sort((a, b) => a.localeCompare(b))) {
    const option = document.createElement("option");
    option.value = category;
    option.textContent = category;
    select.append(option);
  }
  if (state.categories.has(chosen)) select.value = chosen;
}

async function giveLabel(category) {
  const n = state.chosen;
  const id = state.current;
  if (n === null || !id) return;
  clearError();
  $("label-status").textContent = category === null ? `taking back the label of cluster ${n}…`
    : `labelling cluster ${n} ${category}…`;
  try {
    const given = await api(`/scenes/${encodeURIComponent(id)}/clusters/${n}/label`, {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ category }),
    });
    if (state.current !== id) return;
    const cluster = state.clusters.find((c) => c.n === given.n);
    cluster.label = given.label;
    if (given.label && given.label !== "clutter") state.categories.add(given.label);
    fillCategories();
    drawClusters();
    chooseCluster(given.n);
    $("label-status").textContent = given.label === null ? `cluster ${given.n}: label taken back`
      : `cluster ${given.n} labelled ${given.label}`;
  } catch (error) {
    $("label-status").textContent = `cluster ${n} was not labelled`;
    showError(error);
  }
}

function labelSubmit(event) {
  event.preventDefault();
  const typed = $("label-new").value.trim();
  giveLabel(typed || $("label-select").value);
}

// --- teaching: models, training, the active one ---------------------------------------------------

async function loadModels() {
  const listing = await api("/models");
  state.models = listing.models;
  state.active = listing.active;
  $("active-model").textContent = listing.active;
  const list = $("model-list");
  list.replaceChildren();
  for (const model of listing.models) {
    const item = document.createElement("li");
    item.dataset.name = model.name;
    item.classList.toggle("active", model.name === listing.active);
    const accuracy = model.accuracy === null || model.accuracy === undefined ? ""
      : `, accuracy ${(model.accuracy * 100).toFixed(1)} %`;
    const status = model.status === "training" ? `training ${Math.round(model.progress * 100)} %` : model.status;
    item.textContent = `${model.name}: ${status}${accuracy}, ${model.categories.length} categories`;
    if (model.status === "failed" && model.error) item.title = model.error;
    list.append(item);
  }
  fillCategories();
  fillPerceiveModels();
  const training = listing.models.find((m) => m.status === "training");
  if (training && !state.polling) followTraining(training.name);   // a training started earlier goes on
}

function fillPerceiveModels() {
  const select = $("perceive-model");
  const chosen = select.value;
  select.replaceChildren();
  for (const model of state.models.filter((m) => m.status === "ready")) {
    const option = document.createElement("option");
    option.value = model.name;
    option.textContent = model.name === state.active ? `${model.name} (active)` : model.name;
    select.append(option);
  }
  const names = state.models.filter((m) => m.status === "ready").map((m) => m.name);
  select.value = names.includes(chosen) ? chosen : names.includes(state.active) ? state.active : names[0] || "";
}

function showProgress(status) {
  const percent = Math.round(status.progress * 100);
  $("train-status").hidden = false;
  $("train-progress").value = percent;
  $("train-progress-text").textContent = `${status.name}: ${percent} %`;
  const result = $("train-result");
  result.classList.toggle("failed", status.status === "failed");
  if (status.status === "training") {
    result.textContent = "training in the background…";
  } else if (status.status === "ready") {
    const accuracy = status.accuracy === null ? "" : `, cross-validated accuracy ${(status.accuracy * 100).toFixed(1)} %`;
    result.textContent = `${status.name} is ready${accuracy}; categories: ${status.categories.join(", ")}`;
  } else {
    result.textContent = `${status.name} failed: ${status.error || "no reason given"}`;
  }
  $("activate-button").hidden = status.status !== "ready" || status.name === state.active;
  $("activate-button").dataset.name = status.name;
}

const sleep = (ms) => new Promise((resolve) => { setTimeout(resolve, ms); });

// Polls GET /models/{name} until the training is over; its progress in the bar.
async function followTraining(name) {
  state.polling = name;
  $("train-button").disabled = true;
  try {
    for (;;) {
      const status = await api(`/models/${encodeURIComponent(name)}`);
      showProgress(status);
      if (status.status !== "training") {
        if (status.status === "failed") showError(new ApiError(`training ${name} failed: ${status.error}`));
        break;
      }
      await sleep(1000);
    }
    await loadModels();
  } catch (error) {
    $("train-result").textContent = `could not follow the training of ${name}`;
    showError(error);
  } finally {
    state.polling = null;
    $("train-button").disabled = false;
  }
}

async function train(event) {
  event.preventDefault();
  clearError();
  const name = $("train-name").value.trim();
  $("train-button").disabled = true;
  try {
    const status = await api("/models", {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ name, with_bundled: $("train-with-bundled").checked }),
    });
    showProgress(status);
    await followTraining(status.name);
  } catch (error) {
    $("train-button").disabled = false;
    showError(error);
  }
}

async function activate() {
  const name = $("activate-button").dataset.name;
  clearError();
  try {
    const answer = await api("/models/active", {
      method: "PUT",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ name }),
    });
    await loadModels();
    $("activate-button").hidden = true;
    $("train-result").textContent = `${answer.active} is the active model: every capture posted from now on is `
      + "perceived with it";
    $("perceive-model").value = answer.active;
  } catch (error) {
    showError(error);
  }
}

// The scene on show perceived again with another model: a new scene, so that the history has both.
async function perceiveAgain(event) {
  event.preventDefault();
  clearError();
  const id = state.current;
  const model = $("perceive-model").value;
  if (!id || !model) return;
  $("perceive-button").disabled = true;
  $("label-status").textContent = `describing ${id} again with ${model}…`;
  try {
    const created = await api(`/scenes/${encodeURIComponent(id)}/perceive`, {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ model }),
    });
    await loadScenes();
    location.hash = `#/scene/${encodeURIComponent(created.id)}`;
  } catch (error) {
    $("label-status").textContent = `${id} was not described again`;
    showError(error);
  } finally {
    $("perceive-button").disabled = false;
  }
}

// The clusters perception set aside (no objects, no facts), greyed as in the camera view, with the reason.
function showRejected(rejected) {
  const list = $("rejected-list");
  list.replaceChildren();
  for (const cluster of rejected) {
    const item = document.createElement("li");
    const [x, , z] = cluster.centre;
    const [w, h, d] = cluster.size;
    item.textContent = `set aside: ${cluster.reason} — at x ${x.toFixed(2)}, z ${z.toFixed(2)} m, `
      + `${w.toFixed(2)} × ${h.toFixed(2)} × ${d.toFixed(2)} m`;
    list.append(item);
  }
  list.hidden = rejected.length === 0;
}

function askKind() {
  return document.querySelector('input[name="ask-kind"]:checked').value;
}

function setAskPlaceholder() {
  $("ask-input").placeholder = askKind() === "question"
    ? "where is the stool?" : "location_wrt_observer(O, left), is_categorized(O, C)";
}

// A Prolog value from the sandbox's JSON (atoms as strings, compound terms as they come).
function termText(value) {
  return typeof value === "string" || typeof value === "number" ? String(value) : JSON.stringify(value);
}

function bindingsTable(bindings) {
  const names = [...new Set(bindings.flatMap((b) => Object.keys(b)))];
  const table = document.createElement("table");
  const head = table.createTHead().insertRow();
  for (const name of names) {
    const cell = document.createElement("th");
    cell.textContent = name;
    head.append(cell);
  }
  const body = table.createTBody();
  for (const binding of bindings) {
    const row = body.insertRow();
    for (const name of names) row.insertCell().textContent = name in binding ? termText(binding[name]) : "";
  }
  return table;
}

// One question and its answer, the newest first above the earlier ones of this scene.
function answerEntry(kind, text) {
  const entry = document.createElement("div");
  entry.className = `answer-entry ${kind}`;
  const asked = document.createElement("p");
  asked.className = "asked";
  asked.textContent = kind === "question" ? `“${text}”` : `?- ${text}.`;
  const reply = document.createElement("div");
  reply.className = "reply";
  reply.textContent = "…";
  entry.append(asked, reply);
  $("ask-answer").prepend(entry);
  return reply;
}

function showEnglishAnswer(reply, result) {
  const answer = document.createElement("p");
  answer.className = "english-answer";
  answer.textContent = result.answer;
  reply.append(answer);
  if (result.facts.length) {
    const label = document.createElement("p");
    label.className = "muted";
    label.textContent = "from the facts:";
    const because = document.createElement("pre");
    because.className = "because";
    because.textContent = result.facts.map(termText).join("\n");
    reply.append(label, because);
  }
}

function showBindings(reply, result) {
  const verdict = document.createElement("p");
  verdict.className = "prolog-answer";
  const count = result.bindings.length;
  const named = count > 0 && Object.keys(result.bindings[0]).length > 0;
  verdict.textContent = count === 0 ? "false." : !named ? "true."
    : `${count} answer${count === 1 ? "" : "s"}${result.truncated ? " (more not shown)" : ""}`;
  reply.append(verdict);
  if (named) reply.append(bindingsTable(result.bindings));
}

// A question the grammar could not read: where it stopped, and the questions it suggests, each a
// button that asks it.
function showSuggestions(reply, body) {
  reply.replaceChildren();
  const stopped = document.createElement("p");
  stopped.textContent = String(body.detail).split(". Did you mean:")[0] + ".";
  const label = document.createElement("p");
  label.className = "muted";
  label.textContent = "Did you mean:";
  const list = document.createElement("ul");
  list.className = "suggestions";
  for (const suggestion of body.suggestions) {
    const item = document.createElement("li");
    const button = document.createElement("button");
    button.type = "button";
    button.className = "suggestion";
    button.textContent = suggestion;
    button.addEventListener("click", () => {
      $("ask-input").value = suggestion;
      $("ask-form").requestSubmit();
    });
    item.append(button);
    list.append(item);
  }
  reply.append(stopped, label, list);
}

async function ask(event) {
  event.preventDefault();
  clearError();
  const text = $("ask-input").value.trim();
  if (!text || !state.current) return;
  const kind = askKind();
  const reply = answerEntry(kind, text);
  $("ask-button").disabled = true;
  try {
    const result = await api("/ask", {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ [kind]: text, scene: state.current }),
    });
    reply.replaceChildren();
    (kind === "question" ? showEnglishAnswer : showBindings)(reply, result);
  } catch (error) {
    reply.classList.add("refused");
    if (kind === "question" && error.body && Array.isArray(error.body.suggestions)) {
      showSuggestions(reply, error.body);
    } else {
      reply.textContent = error.message;
      showError(error);
    }
  } finally {
    $("ask-button").disabled = false;
  }
}

async function deleteScene() {
  const id = state.current;
  if (!id || !confirm(`Delete ${id}? Its id is never given again.`)) return;
  clearError();
  try {
    await api(`/scenes/${encodeURIComponent(id)}`, { method: "DELETE" });
    state.current = null;
    await loadScenes();
    location.hash = "#/";
  } catch (error) {
    showError(error);
  }
}

// --- two scenes --------------------------------------------------------------------------------

function listing(items) {
  return items.length ? items.map(termText).join("\n") : "(nothing)";
}

async function showDiff(before, after) {
  if (before) $("diff-before").value = before;
  if (after) $("diff-after").value = after;
  before = $("diff-before").value;
  after = $("diff-after").value;
  if (!before || !after) {
    $("diff-result").hidden = true;
    return;
  }
  const result = await api(`/diff?before=${encodeURIComponent(before)}&after=${encodeURIComponent(after)}`);
  showPicture($("diff-picture-before"), before, "top");
  showPicture($("diff-picture-after"), after, "top");
  $("diff-caption-before").textContent = `before: ${before}`;
  $("diff-caption-after").textContent = `after: ${after}`;
  $("diff-text").textContent = result.text || "Nothing changed.";
  $("diff-changes").textContent = listing(result.changes);
  $("diff-plan").textContent = listing(result.plan);
  showSteps(result);
  $("diff-result").hidden = false;
}

// The steps in the order to carry them out, and whether the knowledge base checked them.
function showSteps(result) {
  let list = $("diff-steps");
  if (!list) {
    const card = document.createElement("article");
    card.className = "card";
    const heading = document.createElement("h3");
    heading.textContent = "Steps, in order";
    list = document.createElement("ol");
    list.id = "diff-steps";
    const verdict = document.createElement("p");
    verdict.id = "diff-verified";
    card.append(heading, list, verdict);
    $("diff-result").append(card);
  }
  list.replaceChildren(...(result.steps || []).map((step) => {
    const item = document.createElement("li");
    item.textContent = step.text;
    return item;
  }));
  $("diff-verified").textContent = result.verified
    ? (result.steps || []).length ? "Checked: carried out, these steps give back the earlier scene's facts."
      : "Nothing to do."
    : `Not verified: ${(result.unrestored || []).join(" ")}`;
}

function compare(event) {
  event.preventDefault();
  const before = $("diff-before").value;
  const after = $("diff-after").value;
  location.hash = `#/diff?before=${encodeURIComponent(before)}&after=${encodeURIComponent(after)}`;
}

// --- routes: #/, #/scene/ID, #/diff?before=A&after=B ------------------------------------------

function showView(name) {
  for (const view of ["welcome", "scene", "diff"]) $(`${view}-view`).hidden = view !== name;
  $("nav-scenes").classList.toggle("active", name !== "diff");
  $("nav-diff").classList.toggle("active", name === "diff");
}

async function route() {
  clearError();
  const hash = location.hash.replace(/^#/, "") || "/";
  try {
    const scene = hash.match(/^\/scene\/([^/?]+)$/);
    if (scene) {
      showView("scene");
      await showScene(decodeURIComponent(scene[1]));
    } else if (hash.startsWith("/diff")) {
      showView("diff");
      const query = new URLSearchParams(hash.split("?")[1] || "");
      await showDiff(query.get("before"), query.get("after"));
    } else {
      showView("welcome");
    }
  } catch (error) {
    showError(error);
  }
}

async function start() {
  $("error-close").addEventListener("click", clearError);
  $("upload-form").addEventListener("submit", upload);
  $("upload-file").addEventListener("change", showDepthFields);
  $("label-form").addEventListener("submit", labelSubmit);
  $("clutter-button").addEventListener("click", () => giveLabel("clutter"));
  $("unlabel-button").addEventListener("click", () => giveLabel(null));
  $("train-form").addEventListener("submit", train);
  $("activate-button").addEventListener("click", activate);
  $("perceive-form").addEventListener("submit", perceiveAgain);
  $("ask-form").addEventListener("submit", ask);
  for (const radio of document.querySelectorAll('input[name="ask-kind"]')) {
    radio.addEventListener("change", setAskPlaceholder);
  }
  $("diff-form").addEventListener("submit", compare);
  $("delete-button").addEventListener("click", deleteScene);
  for (const view of ["top", "camera"]) {
    for (const format of ["png", "svg"]) $(`picture-${view}-${format}`).addEventListener("click", openPicture);
  }
  window.addEventListener("hashchange", route);
  try {
    await loadScenes();
    await loadModels();
  } catch (error) {
    showError(error);
  }
  await route();
  document.body.dataset.ready = "true";   // for tests: the first view is on the page
}

start();
