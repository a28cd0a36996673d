"""Stage 5 (in part): EMG timing, its comparison metrics and the reference data.

Gait events, strides and phase normalisation live below the stages, in ``workbench.gait``.
Also the comparison (``compare``) and the report (``report``, ``ostrich-emg-report``).
"""

from workbench.emg.reference import intervals_of, load_muscle_map, load_reference_timing, unmapped
from workbench.emg.timing import (
                                     best_shift_correlation,
                                     circular_difference,
                                     emg_envelope,
                                     envelope_intervals,
                                     intervals_mask,
                                     jaccard,
                                     on_intervals,
                                     timing_errors,
)

__all__ = ["intervals_of", "load_muscle_map", "load_reference_timing", "unmapped",
           "best_shift_correlation", "circular_difference", "emg_envelope", "envelope_intervals",
           "intervals_mask", "jaccard", "on_intervals", "timing_errors"]
