"""bpy helpers shared by the add-on tests and scripts/render_panel_result.py (no pytest)."""
