"""mkdocs hook: the figures under results/ served by the site where the pages link them (``../results/...``, which
GitHub resolves from docs/), so that no figure is copied into docs/."""

import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
LINK = re.compile(r"\]\(((?:\.\./)+)(results/[^)\s]+\.(?:png|gif))\)")


def on_files(files, config):
    for path in sorted((ROOT / "results").rglob("*")):
        if path.suffix in (".png", ".gif"):
            files.append(File(str(path.relative_to(ROOT)), src_dir=str(ROOT), dest_dir=config["site_dir"],
                              use_directory_urls=config["use_directory_urls"]))
    return files


def on_page_markdown(markdown, page, config, files):
    """A page's ``../results/x.png`` (from docs/) as the site's ``results/x.png``, relative to the page."""
    depth = page.file.src_uri.count("/")
    return LINK.sub(lambda m: f"]({'../' * depth}{m.group(2)})" if len(m.group(1)) == 3 * (depth + 1) else m.group(0),
                    markdown)
