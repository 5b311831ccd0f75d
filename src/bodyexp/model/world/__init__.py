"""The world: maps as data, scenario files and the exact geometry of the heading grid."""
