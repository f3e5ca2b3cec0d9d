"""Mission parts above locomotion: the manway search and the tray walk (paper sec. III-E,
III-F)."""

from player.mission.manway_search import ManwaySearch, ManwaySearchConfig
from player.mission.tray_walk import TrayWalkConfig, TrayWalkOutcome, walk_tray

__all__ = ["ManwaySearch", "ManwaySearchConfig", "TrayWalkConfig", "TrayWalkOutcome", "walk_tray"]
