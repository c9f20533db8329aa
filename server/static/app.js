// The qsn3d web page: plain JavaScript over the HTTP API (docs/service.md), no framework, no build step.
// Every value from the API is put in the page as text (textContent), never as HTML.
"use strict";

const $ = (id) => document.getElementById(id);

const state = {
  scenes: [],          // summaries from GET /scenes, oldest first
  current: null,       // the id of the scene on show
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
  form.append("file", file, file.name);
  const isCloud = /\.(pcd|ply)$/i.test(file.name);
  $("upload-status").textContent = isCloud
    ? `perceiving ${file.name}… (the first point cloud may take a while)` : `storing ${file.name}…`;
  $("upload-button").disabled = true;
  try {
    const created = await api("/scenes", { method: "POST", body: form });
    const aside = created.rejected && created.rejected.length ? `, ${created.rejected.length} set aside` : "";
    $("upload-status").textContent = `stored ${file.name} as ${created.id} (${created.objects.length} objects${aside})`;
    $("upload-form").reset();
    await loadScenes();
    location.hash = `#/scene/${encodeURIComponent(created.id)}`;
  } catch (error) {
    $("upload-status").textContent = `${file.name} was not stored`;
    showError(error);
  } finally {
    $("upload-button").disabled = false;
  }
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
  $("scene-meta").textContent = `${stored.objects.length} objects (${categories}) · ${stored.time}${tags}`;
  showRejected(stored.rejected || []);
  $("narrative-a").textContent = described.narratives.A || "(no narrative)";
  $("narrative-b").textContent = described.narratives.B || "(no narrative)";
  $("facts").textContent = facts;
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
  } catch (error) {
    showError(error);
  }
  await route();
  document.body.dataset.ready = "true";   // for tests: the first view is on the page
}

start();
