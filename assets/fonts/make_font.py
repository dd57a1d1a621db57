"""Cut the few CJK glyphs the app shows (凧揚げ and the kite names' kanji) out of Noto Sans CJK JP,
so a browser without a CJK font shows them instead of boxes.

Run once when the set of characters changes (needs fontTools, not a dependency of the app):

    pip install fonttools && python assets/fonts/make_font.py

Source: Noto Sans CJK JP Regular (Debian package fonts-noto-cjk), SIL Open Font License 1.1,
which allows subsetting and redistribution with the licence (assets/fonts/OFL.txt).
"""

from __future__ import annotations

from pathlib import Path

from fontTools import subset  # pyright: ignore[reportMissingImports]
from fontTools.ttLib import TTCollection  # pyright: ignore[reportMissingImports]

SOURCE = Path("/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc")
TEXT = "凧揚げ奴角"  # the panel title's 凧揚げ, and yakko (奴凧) and kaku-dako (角凧) in the docs
OUT = Path(__file__).with_name("takoage-cjk.otf")


def main() -> None:
    fonts = TTCollection(str(SOURCE)).fonts
    jp = next(f for f in fonts if "JP" in f["name"].getDebugName(1))
    opts = subset.Options()
    opts.layout_features = []
    opts.name_IDs = ["*"]
    opts.notdef_outline = False
    sub = subset.Subsetter(opts)
    sub.populate(text=TEXT)
    sub.subset(jp)
    jp.save(str(OUT))
    print(f"{OUT}: {OUT.stat().st_size} bytes, glyphs for {TEXT!r}")


if __name__ == "__main__":
    main()
