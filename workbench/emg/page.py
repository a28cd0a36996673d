"""The EMG report's page: a self-contained HTML document with its own stylesheet (readable on
a laptop screen, printable), the summary of every excitation source against every EMG source,
figures with captions, links to the CSVs, and the command and inputs that made it."""

from __future__ import annotations

import html

import pandas as pd

STYLE = """
body { font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1d1d1f;
       max-width: 70rem; margin: 2rem auto; padding: 0 1.5rem; }
h1 { font-size: 1.6rem; margin-bottom: 0.2rem; } h2 { font-size: 1.2rem; margin-top: 2rem;
     border-bottom: 1px solid #ddd; padding-bottom: 0.2rem; }
p.lead { font-size: 1.05rem; } .muted { color: #666; font-size: 0.9rem; }
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.88rem; }
th, td { border-bottom: 1px solid #e3e3e3; padding: 0.3rem 0.6rem; text-align: right; }
th { background: #f5f5f7; font-weight: 600; } td:first-child, th:first-child { text-align: left; }
figure { margin: 1rem 0; } figure img { width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.88rem; color: #444; margin-top: 0.4rem; }
code, pre { font: 0.85rem ui-monospace, Menlo, Consolas, monospace; background: #f5f5f7; }
pre { padding: 0.6rem; overflow-x: auto; white-space: pre-wrap; }
ul.files li { margin: 0.1rem 0; }
@media print { body { max-width: none; margin: 0; font-size: 11pt; }
               h2 { page-break-after: avoid; } figure, table { page-break-inside: avoid; } }
"""


def table_html(frame: pd.DataFrame, index: bool = True) -> str:
    """A table without pandas' inline borders and classes (the stylesheet draws it)."""
    text = frame.to_html(index=index, float_format="%.2f", border=0, na_rep="–")
    return text.replace(' class="dataframe"', "").replace(' style="text-align: right;"', "")


def summary_table(metrics: pd.DataFrame, labels: dict[str, str]) -> pd.DataFrame:
    """Per excitation source (rows) and measured EMG source (column groups): mean Jaccard and
    mean onset / offset errors (% of the stride) over the reference muscles."""
    columns = {"jaccard": "Jaccard", "onset_error_pct": "onset error (%)",
               "offset_error_pct": "offset error (%)"}
    means = metrics.groupby(["simulation", "source"])[list(columns)].mean()
    table = means.unstack("source")
    table.columns = [f"{columns[metric]}: {labels.get(source, source)}"
                     for metric, source in table.columns]
    ordered = [c for metric in columns.values() for c in table.columns if c.startswith(metric)]
    return table[ordered].rename_axis("excitation source").reset_index()


def figure_html(source: str, caption: str) -> str:
    return (f"<figure><img src='{html.escape(source)}' alt='{html.escape(caption[:80])}'>"
            f"<figcaption>{caption}</figcaption></figure>")


def provenance_html(command: str | None, inputs: list[str], files: list[str]) -> str:
    """The command that made the report, its input files and links to the files it wrote."""
    parts = ["<h2>How this report was made</h2>"]
    if command:
        parts.append(f"<pre>{html.escape(command)}</pre>")
    if inputs:
        parts.append("<p>Inputs:</p><ul class='files'>" + "".join(
            f"<li><code>{html.escape(name)}</code></li>" for name in inputs) + "</ul>")
    parts.append("<p>Files of this report:</p><ul class='files'>" + "".join(
        f"<li><a href='{html.escape(name)}'>{html.escape(name)}</a></li>" for name in files)
        + "</ul>")
    return "\n".join(parts)


def page(title: str, body: list[str]) -> str:
    return ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")
