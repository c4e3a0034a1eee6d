"""Operating schedules, design + schedule in one NLP, and annual energy."""
