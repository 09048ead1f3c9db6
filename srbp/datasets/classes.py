"""Class names shared by the SBU reader and the synthetic generator."""

#: The 8 SBU interaction classes; class folder ``01``..``08`` is index 0..7.
SBU_CLASSES: tuple[str, ...] = (
    "approaching",
    "departing",
    "kicking",
    "pushing",
    "shaking_hands",
    "hugging",
    "exchanging_object",
    "punching",
)
