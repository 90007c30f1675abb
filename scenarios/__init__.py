"""Scenario definitions, the committed object sets and the fixed evaluation scenes."""
