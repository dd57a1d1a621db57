"""Cut the CJK glyphs the app shows (凧揚げ, and every kana, kanji and full-width sign of the
Japanese message catalogues, app/i18n/messages/ja) out of Noto Sans CJK JP, so a browser without a
CJK font (a Linux kiosk, a bare school image) shows the Japanese panel instead of boxes.

Run once when the set of characters changes (needs fontTools, not a dependency of the app):

    pip install fonttools && python assets/fonts/make_font.py

Source: Noto Sans CJK JP Regular (Debian package fonts-noto-cjk), SIL Open Font License 1.1,
which allows subsetting and redistribution with the licence (assets/fonts/OFL.txt).
"""

from __future__ import annotations

import sys
from pathlib import Path

from fontTools import subset  # pyright: ignore[reportMissingImports]
from fontTools.ttLib import TTCollection  # pyright: ignore[reportMissingImports]

SOURCE = Path("/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc")
TITLE = "凧揚げ奴角"  # the panel title's 凧揚げ, and yakko (奴凧) and kaku-dako (角凧) in the docs
OUT = Path(__file__).with_name("takoage-cjk.otf")
ROOT = Path(__file__).resolve().parents[2]


def wide(ch: str) -> bool:
    """A character the page's own (Latin) fonts lack: CJK punctuation, kana, kanji, full-width
    forms (U+3000 and above; Latin, Greek and symbols such as βF, °, ², × are left to them)."""
    return ord(ch) >= 0x3000


def text() -> str:
    """Every character the font must carry, sorted: the title's and the Japanese catalogues'."""
    sys.path.insert(0, str(ROOT))
    from app import i18n

    chars = set(TITLE)
    for v in i18n.catalogue("ja").values():
        chars |= {c for c in v if wide(c)}
    return "".join(sorted(chars))


def main() -> None:
    fonts = TTCollection(str(SOURCE)).fonts
    jp = next(f for f in fonts if "JP" in f["name"].getDebugName(1))
    opts = subset.Options()
    opts.layout_features = []
    opts.name_IDs = ["*"]
    opts.notdef_outline = False
    sub = subset.Subsetter(opts)
    chars = text()
    sub.populate(text=chars)
    sub.subset(jp)
    jp.save(str(OUT))
    print(f"{OUT}: {OUT.stat().st_size} bytes, {len(chars)} characters")


if __name__ == "__main__":
    main()
