"""The one walking loop (:mod:`.loop`), its rules (:mod:`.rules`) and the engine seam (:mod:`.plant`)."""
