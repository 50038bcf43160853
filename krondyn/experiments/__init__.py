"""The paper's Section 5 experiment (:mod:`.paper`)."""
