"""Meshcat scene, replay files and headless-browser checks for quad-drake."""
