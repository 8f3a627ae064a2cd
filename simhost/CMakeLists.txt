# simhost/: see README.md in this folder.
