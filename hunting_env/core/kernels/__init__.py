"""The compiled kernels of the simulator: pure ``@njit`` code, one file per job.

Each module here imports only other kernel modules, numba, numpy and the standard library —
never the dispatcher that runs it (``core/threads.py``) nor a Python-side module
(``tests/test_layout.py`` checks it). The Python side calls them: ``world`` → ``physics``,
``events`` → ``events``, ``observe`` → ``observe``, ``guidance`` → ``guidance_rows``,
``prey`` → ``prey``, all through ``threads`` (which adds the chunked drivers of
``parallel.py`` when threads are on).

==================  =====================================================================
``util``            angle wrapping, norms, borrowed arrays, shared tolerances
``sweep``           swept motion: stop at the first contact, slide along the surface
``contacts``        contact resolution after the motion, the prey's surface contacts
``physics``         the step's motion (``step_physics``)
``ring``            formation latch, angular gaps, the exact l0-ring test and its timing
``trap``            capture v2: trapped (closed ∧ guarded) and held
``events``          the event pass: contacts, formation, capture, reward terms
``observe``         the robots' and the prey's observations
``guidance_params`` the controller's parameter array and codes
``guidance_avoid``  obstacle and robot avoidance, the separation filter
``guidance``        the formation laws and one robot's step (``_paper_row``)
``guidance_rows``   the controller's entry points (rows of views or observations)
``prey``            the scripted prey models
``parallel``        threaded chunk drivers of the serial kernels
``_cache``          numba's disk cache keyed on every source a kernel compiles in
==================  =====================================================================

Importing this package compiles nothing; a kernel compiles (or loads from the disk cache) on
its first call.
"""
