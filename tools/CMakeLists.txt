# tools/: see README.md in this folder.
