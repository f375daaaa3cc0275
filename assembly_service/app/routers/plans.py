"""Placeholder replaced below once the planner lands."""
from fastapi import APIRouter
router = APIRouter()
