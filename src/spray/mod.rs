//! spray
