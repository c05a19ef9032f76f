"""Trials of the paper's basic maneuvers, their statistics and the accuracy reports."""
