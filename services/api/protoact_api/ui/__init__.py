"""Reviewer pages served by the API process at /ui: server-rendered (Jinja2), with htmx (vendored
under static/vendor) for live progress, and a little JavaScript of our own for selecting a program
item and highlighting the text it came from."""
