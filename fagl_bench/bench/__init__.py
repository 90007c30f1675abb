"""Protocols over the world: scene snapshots, (later) evaluation, training, tables."""
