"""The EMG report in a real browser (Chromium, headless, through Playwright): it loads without
console errors, its figure is there and visible, every link resolves, and it names sources
by the sources table's labels."""


from tests.test_emg_report import _synthetic
from workbench.emg.cli import main
from workbench.emg.reference import DATA, load_sources

CHROMIUM = "/usr/bin/chromium"  # Debian's, installed by scripts/install_system_deps.sh


def test_the_report_reads_well_in_a_browser(tmp_path):
    from playwright.sync_api import sync_playwright

    out = tmp_path / "report"
    assert main(["--excitations", f"static_optimisation={_synthetic(tmp_path)}",
                 "--out", str(out)]) == 0
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        errors = []
        page.on("console", lambda message: errors.append(message.text)
                if message.type == "error" else None)
        page.on("pageerror", lambda error: errors.append(str(error)))
        page.goto((out / "report.html").as_uri())
        page.wait_for_load_state("load")
        images = page.eval_on_selector_all("img", "all => all.map(i => [i.getAttribute('src'), "
                                                  "i.complete, i.naturalWidth, "
                                                  "i.getBoundingClientRect().height])")
        links = page.eval_on_selector_all("a", "all => all.map(a => a.getAttribute('href'))")
        text = page.inner_text("body")
        headers = page.eval_on_selector_all("th", "all => all.map(t => t.innerText)")
        font = page.evaluate("getComputedStyle(document.body).fontFamily")
        page.screenshot(path=str(tmp_path / "report.png"), full_page=True)
        browser.close()
    assert errors == []
    assert [src for src, *_ in images] == ["figures/timing.png"]
    assert all(complete and width > 0 and height > 100 for _, complete, width, height in images)
    assert links and all((out / link).is_file() for link in links)
    sources = load_sources(DATA / "sources.csv")
    for source, label in zip(sources.source, sources.label):
        assert source not in text and label in text
    assert any("Jaccard: guinea fowl EMG at 1.5 m/s" in " ".join(h.split()) for h in headers)
    assert "ostrich-emg-report --excitations" in text  # the command that made it
    assert "system-ui" in font  # the report's own stylesheet, not the browser's default
    assert (tmp_path / "report.png").stat().st_size > 10_000
