"""The mission (paper sec. III-E, III-F and Fig. 4): the manway search, mission files, the
state machine and its driver, the run folder's summary and report."""

from player.mission.manway_search import ManwaySearch, ManwaySearchConfig

__all__ = ["ManwaySearch", "ManwaySearchConfig"]
