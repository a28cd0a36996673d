"""``ostrich-mocap``: motion-capture tools over the clip format (``cyclic`` for now)."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from workbench.config import option, parse_config, path_field, run_cli


@dataclass
class CyclicConfig:
    """What ``ostrich-mocap cyclic`` reads and writes."""

    clip: str = option("source clip name (see workbench.mocap.list_clips())", "")
    frames: str = option("the section START:STOP (frame numbers; STOP is the frame after the "
                         "section, where the next repeat begins)", "")
    repeats: int = option("how many times the section is repeated", 4)
    blend: int = option("frames on each side of a join replaced by a smooth (C1) curve", 4)
    name: str = option("name of the new clip (default: CLIP_cyclic)", "")
    model: str = option("model whose clips these are (clips/<model>/)", "ostrich")
    out_file: Path | None = path_field("clip file to write (.npz, required; not overwritten)")


def _cyclic(argv: list[str]) -> int:
    config = parse_config(CyclicConfig, argv, "ostrich-mocap cyclic",
                          "A cyclic clip from a clip's middle section, repeated and joined "
                          "smoothly.")

    def main():
        from workbench.build import build_model
        from workbench.mocap.clips import clip_bytes, load_clip
        from workbench.mocap.cyclic import cyclic_clip
        from workbench.outputs import check_output, refuse_existing, write_files_atomically

        if not config.clip or config.out_file is None:
            raise ValueError("give --clip NAME, --frames START:STOP and --out-file FILE.npz")
        check_output(config.out_file, option="--out-file")
        refuse_existing(config.out_file, option="--out-file")
        try:
            start, stop = (int(part) for part in config.frames.split(":"))
        except ValueError:
            raise ValueError(f"--frames must be START:STOP (two frame numbers), got "
                             f"{config.frames!r}") from None
        source = load_clip(config.clip, config.model)
        model = build_model("full")
        clip, joins = cyclic_clip(model, source, start, stop, config.repeats, config.blend,
                                  config.name or None)
        write_files_atomically({Path(config.out_file): clip_bytes(clip)})
        print(f"{clip.name}: {clip.frames} frames ({clip.duration_s:.2f} s) from {config.clip} "
              f"{start}:{stop} x {config.repeats}; join mismatch before smoothing "
              f"{joins.position_mismatch:.4f} (m or rad), {joins.velocity_mismatch:.3f} per s; "
              f"acceleration at the joins {joins.joined_acceleration_ratio:.2f} x the largest "
              f"elsewhere; wrote {config.out_file}")

    return run_cli(main, (ValueError, FileNotFoundError))


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "cyclic":
        return _cyclic(argv[1:])
    print("usage: ostrich-mocap cyclic --clip NAME --frames START:STOP --out-file FILE.npz "
          "(see ostrich-mocap cyclic --help)", file=sys.stderr)
    return 2
