"""Composed controllers built from one-on-one lookup tables (lookahead, multistep, assignment, tracking)."""
