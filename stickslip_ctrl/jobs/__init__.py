"""The package's jobs: what ``stickslip-ctrl`` runs, on top of the library.

* :mod:`~stickslip_ctrl.jobs.reproduce`: ``stickslip-ctrl reproduce``, the paper end to end;
* :mod:`~stickslip_ctrl.jobs.rig_design`: ``stickslip-ctrl design``, one design for a rig file;
* :mod:`~stickslip_ctrl.jobs.compare`: ``stickslip-ctrl compare``, baselines and designs side by side;
* :mod:`~stickslip_ctrl.jobs.cli`: the command line itself.
"""

#: the jobs' old module paths (``stickslip_ctrl.<name>``), kept for one release: they re-export and warn
MOVED = ("reproduce", "rig_design", "compare", "cli")
