"""Stage 4 (in part): motion clips in the project's format (see ``clips``)."""

from workbench.clips import Clip, import_ostrichrl_clips, list_clips, load_clip

__all__ = ["Clip", "import_ostrichrl_clips", "list_clips", "load_clip"]
