"""The 3-D viewer service: signed links (:mod:`.grants`), the viser server (:mod:`.server`), what a
link may show (:mod:`.load`), the scene in lab coordinates (:mod:`.scene`) and one tab's view
(:mod:`.view`).  Importing the package is light: only :mod:`.server` and :mod:`.view` load viser.
"""
