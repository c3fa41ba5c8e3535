#!/usr/bin/env python3
"""The web page (GET /) in a real browser: headless Chromium through Selenium against
`vantage serve` on a free port.

    test_page.py VANTAGE_BINARY SHARED_MODELS_DIR ARTIFACTS_DIR

Uploads the shared Duck through the file input (and its .gltf with the .bin and texture) and checks that the page reaches the end, that
every view image and the heat map decode at the asked size, and that the facts and views it
shows are those of the JSON a direct HTTP request for the same upload gets; uploads a truncated
GLB and an upload over the limit and checks the errors shown; cancels a slow job and checks the
page says so; asks for, refuses and accepts an API key on a server with keys; meets a full queue
(429: says when, retries once) and a job the service no longer keeps (404). Screenshots (the
page at 1280, 390 and 1920 px, dark, the error, the cancelled job, the key) go to ARTIFACTS_DIR.
Exits 77 (skipped) with a message when Chromium, its driver, Selenium or the shared models are
absent.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
import uuid

SKIP = 77


def skip(why):
    print(f"skipped: {why}")
    sys.exit(SKIP)


if len(sys.argv) != 4:
    print(__doc__)
    sys.exit(2)
VANTAGE, MODELS, ARTIFACTS = (os.path.abspath(a) for a in sys.argv[1:4])  # the file input wants absolute paths
DUCK = os.path.join(MODELS, "gltf-sample-assets/Duck/glTF-Binary/Duck.glb")
SLOW = os.path.join(MODELS, "odedstein-meshes/armadillo.obj")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import WebDriverWait
except ImportError:
    skip("python3-selenium is not installed (scripts/setup installs it)")
if not CHROMIUM or not DRIVER:
    skip("chromium or chromedriver is not installed (scripts/setup installs them)")
if not os.path.isfile(DUCK) or not os.path.isfile(SLOW):
    skip(f"the shared models are absent ({MODELS})")

UPLOAD_LIMIT = 2 << 20  # the server's limits.max_upload_bytes here: the slow model fits, a 3 MiB file does not
failures = []


def check(name, condition, detail=""):
    print(("ok: " if condition else "FAILED: ") + name + ("" if condition or not detail else f" ({detail})"))
    if not condition:
        failures.append(name)


class Server:
    """`vantage serve` on a free port, its log in a file, stopped with SIGTERM."""

    def __init__(self, work, name, *flags):
        self.log_path = os.path.join(work, f"{name}.log")
        self.log = open(self.log_path, "w")
        self.process = subprocess.Popen(
            [VANTAGE, "serve", "--port", "0", "--host", "127.0.0.1", "--server.warm_up", "false",
             "--roi.max_vertices", "600", "--shutdown.grace_s", "2", *flags],
            stdout=self.log, stderr=subprocess.STDOUT)
        self.port = None
        for _ in range(200):
            m = re.search(r"listening on 127\.0\.0\.1:(\d+)", open(self.log_path).read())
            if m:
                self.port = int(m.group(1))
                break
            if self.process.poll() is not None:
                break
            time.sleep(0.05)
        if not self.port:
            raise RuntimeError(f"vantage serve did not start: {open(self.log_path).read()[-2000:]}")
        self.url = f"http://127.0.0.1:{self.port}"

    def stop(self):
        self.process.terminate()
        try:
            self.process.wait(15)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.log.close()


def post_job(url, query, path, key=None):
    """POST /v1/jobs with one multipart part, as the page sends it; the job's final status."""
    boundary = uuid.uuid4().hex
    name = os.path.basename(path)
    body = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"file0\"; filename=\"{name}\"\r\n"
            f"Content-Type: application/octet-stream\r\n\r\n").encode() + open(path, "rb").read() + f"\r\n--{boundary}--\r\n".encode()
    headers = {"Content-Type": f"multipart/form-data; boundary={boundary}"}
    if key:
        headers["Authorization"] = f"Bearer {key}"
    with urllib.request.urlopen(urllib.request.Request(f"{url}/v1/jobs?{query}", body, headers), timeout=60) as r:
        job = json.load(r)
    for _ in range(1200):
        with urllib.request.urlopen(urllib.request.Request(f"{url}/v1/jobs/{job['id']}", headers=headers), timeout=60) as r:
            status = json.load(r)
        if status["status"] not in ("queued", "running"):
            return status
        time.sleep(0.1)
    raise RuntimeError("the direct job did not finish")


def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1280,1000",
              "--no-first-run", "--disable-extensions", "--disable-background-networking"):
        options.add_argument(a)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(DRIVER), options=options)


def text(driver, element_id):
    return driver.find_element(By.ID, element_id).text


def visible(driver, element_id):
    return driver.find_element(By.ID, element_id).is_displayed()


def wait_for_end(driver, seconds):
    """Until the progress label says the run ended; returns the label."""
    WebDriverWait(driver, seconds, 0.1).until(lambda d: text(d, "progress-label") in ("Done", "Failed", "Cancelled"))
    return text(driver, "progress-label")


def set_field(driver, element_id, value):
    e = driver.find_element(By.ID, element_id)
    e.clear()
    if value:
        e.send_keys(value)


def start_job(driver, files, size=None, views=None, spp=None):
    """Sets the options given, picks `files` (paths, one per line) and clicks Make thumbnails."""
    for element_id, value in (("opt-size", size), ("opt-views", views), ("opt-spp", spp)):
        if value is not None:
            set_field(driver, element_id, value)
    driver.find_element(By.ID, "files").send_keys(files)
    driver.find_element(By.ID, "start").click()


def screenshot(driver, width, path, dark=False):
    """The whole page at `width` CSS pixels (its full height), light or dark."""
    driver.execute_cdp_cmd("Emulation.setEmulatedMedia", {"features": [{"name": "prefers-color-scheme", "value": "dark" if dark else "light"}]})
    metrics = {"width": width, "height": 800, "deviceScaleFactor": 1, "mobile": width < 600}
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", metrics)
    time.sleep(0.2)
    height = driver.execute_script("return document.documentElement.scrollHeight")
    overflow = driver.execute_script("return document.documentElement.scrollWidth")
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", dict(metrics, height=min(int(height), 8000)))
    time.sleep(0.2)
    driver.save_screenshot(path)
    driver.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})
    driver.execute_cdp_cmd("Emulation.setEmulatedMedia", {"features": []})
    return int(overflow)


def policy_violations(driver):
    """Console messages of refused scripts, styles or images, and uncaught errors."""
    return [e["message"] for e in driver.get_log("browser")
            if "Content Security Policy" in e["message"] or "Refused to" in e["message"] or "Uncaught" in e["message"]]


def number_in(s):
    m = re.search(r"-?\d+(?:\.\d+)?", s.replace(",", ""))
    return float(m.group(0)) if m else None


def test_duck(driver, server, downloads_dir):
    driver.get(server.url + "/")
    check("the page's title", "Vantage" in driver.title, driver.title)
    check("no key is asked without auth.api_keys", not visible(driver, "key-section"))
    check("the start button waits for files", not driver.find_element(By.ID, "start").is_enabled())
    set_field(driver, "opt-size", "64")
    set_field(driver, "opt-views", "2")
    set_field(driver, "opt-spp", "4")
    driver.find_element(By.ID, "files").send_keys(DUCK)
    check("the chosen file is listed by name", "Duck.glb" in text(driver, "file-list"), text(driver, "file-list"))
    unlabelled = driver.execute_script(
        "return Array.from(document.querySelectorAll('input, select, button'))"
        ".filter(e => !(e.labels && e.labels.length) && !e.textContent.trim()).map(e => e.id || e.outerHTML)")
    check("every control has a label", not unlabelled, str(unlabelled))
    # From the keyboard alone: Tab reaches every control of the form, in the page's order.
    reached = []
    for _ in range(20):  # more than one round of the page's tab stops
        ActionChains(driver).send_keys(Keys.TAB).perform()  # to whatever has focus (send_keys on a file input names a file)
        reached.append(driver.switch_to.active_element.get_attribute("id"))
    wanted = ["files", "opt-size", "opt-views", "opt-spp", "opt-format", "opt-background", "opt-up", "start"]
    first = reached.index("files") if "files" in reached else 0
    round_ = reached[first:] + reached[:first]
    check("Tab reaches the files, every option and the start button in order",
          [r for r in round_ if r in wanted][:len(wanted)] == wanted, str(reached))
    for _ in range(20):
        if driver.switch_to.active_element.get_attribute("id") == "start":
            break
        ActionChains(driver).send_keys(Keys.TAB).perform()
    ActionChains(driver).send_keys(Keys.ENTER).perform()  # the start button focused: the keyboard starts the job
    end = wait_for_end(driver, 90)
    check("the Duck's job is done", end == "Done", f"{end}: {text(driver, 'status')} {text(driver, 'error')}")
    check("the progress bar reached the end", driver.find_element(By.ID, "progress").get_property("value") == 1)
    WebDriverWait(driver, 10).until(lambda d: d.execute_script(
        "return Array.from(document.querySelectorAll('#result-section img')).every(i => i.complete)"))
    images = driver.execute_script(
        "return Array.from(document.querySelectorAll('#views img')).map(i => [i.naturalWidth, i.naturalHeight])")
    heat = driver.execute_script("const i = document.querySelector('#heatmap-frame img'); return i ? [i.naturalWidth, i.naturalHeight] : null")

    direct = post_job(server.url, "size=64&views=2&spp=4&heatmap=true", DUCK)
    check("the direct request is done", direct["status"] == "done", json.dumps(direct)[:300])
    result = direct["result"]
    views = sorted(result["views"], key=lambda v: v["rank"])
    check("one image per view of the JSON", len(images) == len(views) and len(views) >= 1, f"{images} vs {len(views)} views")
    check("every view decodes at 64 × 64", all(w == 64 and h == 64 for w, h in images), str(images))
    check("the heat map decodes at 64 × 64", heat == [64, 64], str(heat))

    facts = {e.get_attribute("data-fact"): e.text for e in driver.find_elements(By.CSS_SELECTOR, "#facts dd")}
    model = result["model"]
    check("format as in the JSON", facts.get("format") == model["format"], f"{facts.get('format')} vs {model['format']}")
    for key in ("vertices", "triangles", "components"):
        shown = facts.get(key, "").replace(",", "")
        check(f"{key} as in the JSON", shown == str(model[key]), f"{shown} vs {model[key]}")
    shown_up = [number_in(x) for x in re.findall(r"-?\d+\.\d+", facts.get("up", ""))]
    check("up as in the JSON", len(shown_up) == 3 and all(abs(a - b) < 1e-3 for a, b in zip(shown_up, result["up"])),
          f"{facts.get('up')} vs {result['up']}")
    check("the up estimate's source as in the JSON", f"({result['up_estimate']['source']})" in facts.get("up_source", ""),
          facts.get("up_source"))
    check("the upload's digest as in the JSON", facts.get("sha256") == model["sha256"])

    figures = driver.find_elements(By.CSS_SELECTOR, "#views figure")
    ranks = [int(f.get_attribute("data-rank")) for f in figures]
    check("views in rank order", ranks == [v["rank"] for v in views], str(ranks))
    for f, v in zip(figures, views):
        az = number_in(f.find_element(By.CSS_SELECTOR, ".azimuth").text)
        el = number_in(f.find_element(By.CSS_SELECTOR, ".elevation").text)
        gain = number_in(f.find_element(By.CSS_SELECTOR, ".gain").text)
        check(f"view {v['rank']}: azimuth, elevation and gain as in the JSON",
              abs(az - v["azimuth_deg"]) <= 0.051 and abs(el - v["elevation_deg"]) <= 0.051 and abs(gain - v["interest_gain"]) <= 0.0006,
              f"{az} {el} {gain} vs {v['azimuth_deg']} {v['elevation_deg']} {v['interest_gain']}")
    stages = [r.get_attribute("data-stage") for r in driver.find_elements(By.CSS_SELECTOR, "#timings-body tr")]
    check("a bar per stage and the total", stages == ["load", "prepare", "roi", "views", "render", "encode", "total"], str(stages))
    widths = driver.execute_script("return Array.from(document.querySelectorAll('#timings-body .bar')).map(b => b.getBoundingClientRect().width)")
    check("the total's bar is the longest and full", widths and max(widths) == widths[-1] and widths[-1] > 0, str(widths))
    downloads = [(a.text, a.get_attribute("download")) for a in driver.find_elements(By.CSS_SELECTOR, "#downloads a")]
    check("a download per view, the heat map and the JSON", len(downloads) == len(views) + 2
          and downloads[-1][1] == "Duck-result.json" and downloads[0][1] == "Duck-view1.png", str(downloads))
    # The links clicked as a person would: the files land in the download folder.
    links = driver.find_elements(By.CSS_SELECTOR, "#downloads a")
    links[-1].click()
    links[0].click()
    json_path, png_path = os.path.join(downloads_dir, "Duck-result.json"), os.path.join(downloads_dir, "Duck-view1.png")
    for _ in range(100):
        if os.path.isfile(json_path) and os.path.isfile(png_path):
            break
        time.sleep(0.1)
    check("the JSON download is the job's result", os.path.isfile(json_path) and json.load(open(json_path)) == result)
    check("the image download is the first view's PNG", os.path.isfile(png_path)
          and open(png_path, "rb").read()[:8] == b"\x89PNG\r\n\x1a\n")

    overflow = screenshot(driver, 1280, os.path.join(ARTIFACTS, "duck-1280.png"))
    check("nothing wider than 1280 px", overflow <= 1280, str(overflow))
    overflow = screenshot(driver, 390, os.path.join(ARTIFACTS, "duck-390.png"))
    check("nothing wider than a 390 px phone", overflow <= 390, str(overflow))
    overflow = screenshot(driver, 1920, os.path.join(ARTIFACTS, "duck-1920.png"))
    check("nothing wider than 1920 px", overflow <= 1920, str(overflow))
    screenshot(driver, 1920, os.path.join(ARTIFACTS, "duck-1920-dark.png"), dark=True)
    background = driver.execute_script("return getComputedStyle(document.body).backgroundColor")
    check("light by default", background == "rgb(246, 247, 249)", background)


def test_errors(driver, server, work):
    truncated = os.path.join(work, "truncated.glb")
    with open(DUCK, "rb") as f:
        data = f.read()
    with open(truncated, "wb") as f:
        f.write(data[: len(data) // 3])
    driver.get(server.url + "/")
    start_job(driver, truncated)
    end = wait_for_end(driver, 60)
    check("a truncated GLB fails", end == "Failed", end)
    check("its error is shown", visible(driver, "error-section"))
    code, message = text(driver, "error-code"), text(driver, "error-message")
    check("with the API's code", code == "invalid_input", code)
    check("and a message", len(message) > 10, message)
    check("no result is shown", not visible(driver, "result-section"))
    screenshot(driver, 1280, os.path.join(ARTIFACTS, "truncated-glb.png"))

    # Markup in a file name and in an error message (the service quotes the missing buffer's
    # URI) stays text.
    markup = "<img src=x onerror=window.injected=1>"
    hostile = os.path.join(work, f"{markup}.gltf")
    with open(hostile, "w") as f:
        json.dump({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36, "uri": f"{markup}.bin"}]}, f)
    driver.get(server.url + "/")
    start_job(driver, hostile)
    end = wait_for_end(driver, 60)
    message = text(driver, "error-message")
    check("markup in a file name is shown as text", markup in text(driver, "file-list"), text(driver, "file-list"))
    check("markup quoted in an error message is shown as text", end == "Failed" and markup in message, f"{end}: {message}")
    check("and neither became an element", driver.execute_script(
        "return document.querySelectorAll('#file-list img, #error-section img').length === 0 && window.injected === undefined"))

    big = os.path.join(work, "big.stl")
    with open(big, "wb") as f:
        f.write(b"\0" * (UPLOAD_LIMIT + (1 << 20)))
    driver.get(server.url + "/")  # Chromedriver adds to a multiple file input's files; a person's pick replaces them
    start_job(driver, big)
    end = wait_for_end(driver, 60)
    code, detail = text(driver, "error-code"), text(driver, "error-detail")
    check("an upload over the limit fails", end == "Failed", end)
    check("as too_large, stating the limit", code == "too_large" and "2.0 MiB" in detail, f"{code}: {text(driver, 'error-message')} / {detail}")
    screenshot(driver, 1280, os.path.join(ARTIFACTS, "too-large.png"))


def test_gltf_files(driver, server):
    """A .gltf with its .bin and texture, dropped together: one multipart request of three parts."""
    folder = os.path.join(MODELS, "gltf-sample-assets/Duck/glTF")
    names = ["Duck.gltf", "Duck0.bin", "DuckCM.png"]
    driver.get(server.url + "/")
    set_field(driver, "opt-size", "32")
    set_field(driver, "opt-views", "1")
    set_field(driver, "opt-spp", "1")
    driver.find_element(By.ID, "files").send_keys("\n".join(os.path.join(folder, n) for n in names))
    # Dropped instead: the picked File objects moved into a drop event on the drop zone (Selenium
    # cannot drag files from the desktop), the input emptied.
    listed = driver.execute_script("""
        const input = document.getElementById('files');
        const dt = new DataTransfer();
        for (const f of input.files) dt.items.add(f);
        input.value = '';
        input.dispatchEvent(new Event('change'));
        const before = document.querySelectorAll('#file-list li').length;
        document.getElementById('drop-zone').dispatchEvent(new DragEvent('drop', {dataTransfer: dt, bubbles: true, cancelable: true}));
        return before;""")
    WebDriverWait(driver, 10).until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#file-list li")) == 3)
    check("the emptied input lists nothing; the drop lists the three files", listed == 0, str(listed))
    driver.find_element(By.ID, "start").click()
    end = wait_for_end(driver, 60)
    check("a .gltf with its .bin and texture is done", end == "Done", f"{end}: {text(driver, 'error')}")
    files = driver.find_element(By.CSS_SELECTOR, '#facts dd[data-fact="files"]').text
    check("the result lists the three files", all(n in files for n in names), files)
    fmt = driver.find_element(By.CSS_SELECTOR, '#facts dd[data-fact="format"]').text
    check("as a gltf", fmt == "gltf", fmt)


def test_cancel(driver, server):
    driver.get(server.url + "/")
    start_job(driver, SLOW, size="1024", views="4", spp="1024")
    # Cancel once the job runs, from the keyboard (the button focused, Enter).
    WebDriverWait(driver, 60, 0.05).until(lambda d: re.match(r"(prepare|roi|views|render):", text(d, "progress-label")))
    running = text(driver, "progress-label")
    cancel = driver.find_element(By.ID, "cancel")
    check("Cancel is enabled while the job runs", cancel.is_enabled())
    cancel.send_keys(Keys.ENTER)
    end = wait_for_end(driver, 60)
    check("the page says cancelled", end == "Cancelled" and "ancelled" in text(driver, "status"), f"{running} → {end}: {text(driver, 'status')}")
    check("no error, no result after a cancel", not visible(driver, "error-section") and not visible(driver, "result-section"))
    check("the start button is back", driver.find_element(By.ID, "start").is_enabled())
    screenshot(driver, 1280, os.path.join(ARTIFACTS, "cancelled.png"))


def test_key(driver, work):
    key = "page-test-key"
    server = Server(work, "serve-auth", "--auth.api_keys", key)
    try:
        with urllib.request.urlopen(server.url + "/", timeout=10) as r:
            check("the page is served without a key", r.status == 200)
        driver.get(server.url + "/")
        WebDriverWait(driver, 10).until(lambda d: visible(d, "key-section"))
        check("a key is asked for", "needs an API key" in text(driver, "key-reason"), text(driver, "key-reason"))
        field = driver.find_element(By.ID, "api-key")
        check("the key field has focus", driver.switch_to.active_element == field)
        field.send_keys("wrong-key", Keys.ENTER)
        refused = WebDriverWait(driver, 10).until(lambda d: "refused" in text(d, "key-reason"))
        check("a wrong key is refused", refused)
        field.clear()
        field.send_keys(key, Keys.ENTER)
        accepted = WebDriverWait(driver, 10).until(lambda d: "accepts" in text(d, "key-reason"))
        check("the right key is accepted", accepted)
        screenshot(driver, 1280, os.path.join(ARTIFACTS, "key.png"))
        driver.get(server.url + "/")  # the key stays in local storage
        WebDriverWait(driver, 10).until(lambda d: "accepts" in text(d, "key-reason"))
        start_job(driver, DUCK, size="32", views="1", spp="1")
        end = wait_for_end(driver, 60)
        check("a job with the stored key is done", end == "Done", f"{end}: {text(driver, 'error')}")
        driver.find_element(By.ID, "key-forget").click()
        asked = WebDriverWait(driver, 10).until(lambda d: "needs an API key" in text(d, "key-reason"))
        check("a forgotten key is asked for again", asked)
    finally:
        server.stop()


def submit(url, query, path):
    """POST /v1/jobs without waiting: the job's id."""
    boundary = uuid.uuid4().hex
    body = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"file0\"; filename=\"{os.path.basename(path)}\"\r\n\r\n").encode() \
        + open(path, "rb").read() + f"\r\n--{boundary}--\r\n".encode()
    request = urllib.request.Request(f"{url}/v1/jobs?{query}", body, {"Content-Type": f"multipart/form-data; boundary={boundary}"})
    with urllib.request.urlopen(request, timeout=60) as r:
        return json.load(r)["id"]


def test_busy(driver, work):
    """A full queue: the page's upload gets 429, says when it retries, and retries once by itself."""
    server = Server(work, "serve-busy", "--queue.max_queued", "1", "--queue.workers", "1")
    try:
        running = submit(server.url, "size=512&spp=1024&views=4", SLOW)
        queued = submit(server.url, "size=500&spp=1024&views=4", SLOW)
        driver.get(server.url + "/")
        start_job(driver, DUCK, size="32", views="1", spp="1")
        WebDriverWait(driver, 30, 0.1).until(lambda d: "Retrying in" in text(d, "status"))
        status = text(driver, "status")
        check("a 429 says when the page retries", re.search(r"\b429 busy: .*Retrying in [1-5] s", status) is not None, status)
        for job in (queued, running):  # the queue empties before the retry
            urllib.request.urlopen(urllib.request.Request(f"{server.url}/v1/jobs/{job}", method="DELETE"), timeout=30).close()
        end = wait_for_end(driver, 60)
        check("the retry went through", end == "Done", f"{end}: {text(driver, 'status')} {text(driver, 'error')}")
        posts = re.findall(r"POST /v1/jobs (\d+)", open(server.log_path).read())
        check("one 429, then the one retry", posts == ["202", "202", "429", "202"], str(posts))
    finally:
        server.stop()


def test_forgotten(driver, work):
    """A job the service no longer keeps (queue.keep_finished 0 forgets it as it ends): the 404 is said."""
    server = Server(work, "serve-forgetful", "--queue.keep_finished", "0")
    try:
        driver.get(server.url + "/")
        start_job(driver, DUCK, size="32", views="1", spp="1")
        end = wait_for_end(driver, 60)
        code, detail = text(driver, "error-code"), text(driver, "error-detail")
        check("a forgotten job fails as not_found, saying it is no longer kept", end == "Failed" and code == "not_found"
              and "no longer keeps" in detail, f"{end}: {code} / {detail}")
    finally:
        server.stop()


def main():
    os.makedirs(ARTIFACTS, exist_ok=True)
    for old in os.listdir(ARTIFACTS):  # only this run's screenshots stay
        if old.endswith(".png"):
            os.remove(os.path.join(ARTIFACTS, old))
    work = tempfile.mkdtemp(prefix="vantage-page-")
    server = Server(work, "serve", "--limits.max_upload_bytes", str(UPLOAD_LIMIT))
    driver = None
    try:
        driver = browser()
        downloads = os.path.join(work, "downloads")
        os.makedirs(downloads)
        driver.execute_cdp_cmd("Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": downloads})
        driver.set_page_load_timeout(30)
        with urllib.request.urlopen(server.url + "/", timeout=10) as r:
            csp = r.headers.get("Content-Security-Policy")
            check("the page's CSP", csp == "default-src 'self'; img-src 'self' data: blob:; object-src 'none'; frame-ancestors 'none'", csp)
            check("nosniff", r.headers.get("X-Content-Type-Options") == "nosniff")
        for name, run in (("duck", lambda: test_duck(driver, server, downloads)), ("errors", lambda: test_errors(driver, server, work)),
                          ("gltf-files", lambda: test_gltf_files(driver, server)), ("cancel", lambda: test_cancel(driver, server)), ("key", lambda: test_key(driver, work)),
                          ("busy", lambda: test_busy(driver, work)), ("forgotten", lambda: test_forgotten(driver, work))):
            start = time.monotonic()
            try:
                run()
            except Exception as e:  # a timeout or a missing element: this part failed, the others still run
                check(f"{name}: ran to its end", False, f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}")
                try:
                    driver.save_screenshot(os.path.join(ARTIFACTS, f"failed-{name}.png"))
                except Exception:
                    pass
            violations = policy_violations(driver)
            check(f"{name}: nothing refused by the policy, no uncaught error", not violations, "; ".join(violations)[:500])
            print(f"   {name}: {time.monotonic() - start:.1f} s")
    finally:
        if driver:
            driver.quit()
        server.stop()
        shutil.rmtree(work, ignore_errors=True)
    print(f"{len(failures)} failed; screenshots in {ARTIFACTS}")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
