"""User problem class → discretised Pyomo DAE model."""

from pyomo_robocop.model.modes import Mode, ModeError, ModeTranscription, transcribe_modes
from pyomo_robocop.model.transcription import Point, Transcription, transcribe

__all__ = ["Mode", "ModeError", "ModeTranscription", "Point", "Transcription", "transcribe", "transcribe_modes"]
