"""The episode engine, in parts that can be read and tested alone.

- :mod:`mrta.episode.engine`: :func:`run_episode`, the time loop and event handling;
- :mod:`mrta.episode.allocation`: the auction step (bidders, bids, winner);
- :mod:`mrta.episode.ledger`: cost / reward / score accounting;
- :mod:`mrta.episode.dispatch`: the composite observer.

The record types (:class:`EpisodeResult` and others) live in :mod:`mrta.records`.
"""

from mrta.episode.engine import Engine, episode_time_cap, final_thetas, run_episode
from mrta.records import EpisodeResult

__all__ = ["Engine", "EpisodeResult", "episode_time_cap", "final_thetas", "run_episode"]
