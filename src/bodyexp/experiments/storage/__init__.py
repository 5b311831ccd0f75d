"""Storage of results: the SQLite results database (:mod:`.store`), what every value read
from it must be (:mod:`.integrity`), what it holds for people (:mod:`.catalog`) and its
export as tables (:mod:`.export`)."""
