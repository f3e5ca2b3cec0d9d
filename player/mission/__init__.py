"""Mission parts above locomotion: the manway search (paper sec. III-E, III-F)."""

from player.mission.manway_search import ManwaySearch, ManwaySearchConfig

__all__ = ["ManwaySearch", "ManwaySearchConfig"]
